// `lsre inspect` (see inspect_command.hpp).
#include "inspect_command.hpp"

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "lsre/daemon/sha256.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/models/model_metadata.hpp"
#include "lsre/models/safetensors.hpp"

namespace lsre::tools {
namespace {

int inspect(const std::string& path, bool json_only) {
  // The same checks lsred makes: every tensor against the architecture.
  const models::Model model = models::load_model(path);
  const models::SafetensorsFile file = models::read_safetensors(path);
  const std::string metadata_text = models::metadata_to_json(model.metadata);
  if (json_only) {
    std::printf("%s\n", nlohmann::json::parse(metadata_text).dump(2).c_str());
    return 0;
  }
  std::printf("%s\n", path.c_str());
  std::printf("  sha256     %s   (lsred.toml [model] sha256)\n", daemon::sha256_of_file(path).c_str());
  std::printf("  metadata\n%s\n", nlohmann::json::parse(metadata_text).dump(4).c_str());
  std::printf("  tensors\n");
  std::size_t parameters = 0;
  for (const auto& [name, entry] : file.tensors) {
    std::string shape;
    std::size_t count = 1;
    for (std::int64_t size : entry.shape) {
      shape += (shape.empty() ? "" : " x ") + std::to_string(size);
      count *= static_cast<std::size_t>(size);
    }
    parameters += count;
    std::printf("    %-32s %-4s %s\n", name.c_str(), entry.dtype.c_str(), shape.c_str());
  }
  std::printf("  %zu tensors, %zu parameters\n", file.tensors.size(), parameters);
  return 0;
}

}  // namespace

void add_inspect_command(CLI::App& app, int& exit_code) {
  auto path = std::make_shared<std::string>();
  auto json_only = std::make_shared<bool>(false);
  CLI::App* command = app.add_subcommand("inspect", "Check a model file and print its metadata and tensors");
  command->add_option("model", *path, "The .safetensors model file")->required();
  command->add_flag("--json", *json_only, "Print only the metadata, as JSON");
  command->callback([path, json_only, &exit_code] {
    try {
      exit_code = inspect(*path, *json_only);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "lsre inspect: %s\n", error.what());
      exit_code = 1;
    }
  });
}

}  // namespace lsre::tools
