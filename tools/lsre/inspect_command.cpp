// `lsre inspect` (see inspect_command.hpp).
#include "inspect_command.hpp"

#include "default_paths.hpp"
#include "inspect_files.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "lsre/config/config_error.hpp"
#include "lsre/dataset/clip_check.hpp"
#include "lsre/hal/dbc.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/models/model_metadata.hpp"
#include "lsre/models/safetensors.hpp"
#include "lsre/models/sha256.hpp"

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
  std::printf("  sha256     %s   (lsred.toml [model] sha256)\n", models::sha256_of_file(path).c_str());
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

/// A clip folder (simulated, or one of lsred's recordings): whole and readable.
int inspect_clip(const std::string& folder, const std::string& dbc) {
  const dataset::ClipCheck check = dataset::check_clip(folder, dbc);
  const dataset::ClipMeta& meta = check.meta;
  std::printf("%s: a clip from %s, %s\n", folder.c_str(), meta.source.c_str(),
              meta.events.empty() && meta.category == "unknown" ? "without ground truth" : meta.category.c_str());
  std::printf("  frames     %d at %.3g fps (%.1f s)\n", meta.frames, meta.fps, meta.duration_s);
  for (std::size_t view = 0; view < meta.views.size(); ++view) {
    std::printf("  camera     %-6s %s, %d images\n", meta.views[view].c_str(), check.image_sizes[view].c_str(),
                meta.frames);
  }
  if (check.frames_without_ego.empty()) {
    std::printf("  can.log    every ego quantity at every frame (%s)\n", dbc.c_str());
  } else {
    std::printf("  can.log    no valid ego state at %zu frames, %d..%d, where lsred reported FAULT (%s)\n",
                check.frames_without_ego.size(), check.frames_without_ego.front(), check.frames_without_ego.back(),
                dbc.c_str());
  }
  std::printf("  events     %zu\n", meta.events.size());
  if (check.has_labels) std::printf("  labels.csv %zu of %d frames labelled\n", check.labelled_frames, meta.frames);
  if (check.has_reports) std::printf("  reports    %zu rows (lsred's own reports)\n", check.report_rows);
  return 0;
}

const char* multiplexing_text(const hal::DbcSignal& signal) {
  if (signal.multiplexing == hal::Multiplexing::multiplexor) return " multiplexor";
  if (signal.multiplexing == hal::Multiplexing::multiplexed)
    return signal.also_multiplexor ? " multiplexed multiplexor" : " multiplexed";
  return "";
}

const char* value_type_text(const hal::DbcSignal& signal) {
  if (signal.value_type == hal::SignalValueType::float32) return " float32";
  if (signal.value_type == hal::SignalValueType::float64) return " float64";
  return signal.is_signed ? " signed" : " unsigned";
}

/// A DBC file: its messages and signals as lsre reads them, then its warnings.
int inspect_dbc(const std::string& path) {
  const hal::DbcDatabase database = hal::load_dbc(path);
  std::printf("%s: %zu messages\n", path.c_str(), database.messages.size());
  for (const hal::DbcMessage& message : database.messages) {
    std::printf("  %s 0x%X%s, %d bytes, from %s\n", message.name.c_str(), message.id,
                message.extended ? " (extended)" : "", message.length, message.transmitter.c_str());
    for (const hal::DbcSignal& signal : message.signals) {
      std::printf("    %-24s %3d|%-2d @%d%s x%g %+g [%g, %g] \"%s\"%s", signal.name.c_str(), signal.start_bit,
                  signal.length, signal.byte_order == hal::ByteOrder::little_endian ? 1 : 0, value_type_text(signal),
                  signal.factor, signal.offset, signal.minimum, signal.maximum, signal.unit.c_str(),
                  multiplexing_text(signal));
      if (signal.multiplexing == hal::Multiplexing::multiplexed) {
        std::printf(" by %s", signal.multiplexor_name.empty() ? "M" : signal.multiplexor_name.c_str());
        if (signal.multiplex_ranges.empty()) std::printf(" = %lld", static_cast<long long>(signal.multiplex_value));
        for (const hal::MultiplexRange& range : signal.multiplex_ranges) {
          std::printf(" %lld-%lld", static_cast<long long>(range.first), static_cast<long long>(range.last));
        }
      }
      if (!signal.value_names.empty()) std::printf(", %zu value names", signal.value_names.size());
      std::printf("\n");
    }
  }
  for (const std::string& warning : database.warnings) std::printf("warning: %s\n", warning.c_str());
  return 0;
}

}  // namespace

void add_inspect_command(CLI::App& app, int& exit_code) {
  auto path = std::make_shared<std::string>();
  auto json_only = std::make_shared<bool>(false);
  auto dbc = std::make_shared<std::string>(default_ego_dbc());
  CLI::App* command = app.add_subcommand(
      "inspect",
      "Check a model file, a clip folder, a DBC file, a candump log, lsred.toml or a VLM config, meta.json, "
      "labels.csv or splits.json: a summary and exit 0, or the problem and exit 1 (a broken file) or 2 (a bad "
      "config)");
  command
      ->add_option("path", *path,
                   "A .safetensors model, a clip folder, a .dbc, a candump .log, a .toml config, meta.json, "
                   "labels.csv or splits.json")
      ->required();
  command->add_flag("--json", *json_only, "Model: print only the metadata, as JSON");
  command->add_option("--dbc", *dbc, "Clip: the DBC of its can.log")->capture_default_str();
  command->callback([path, json_only, dbc, &exit_code] {
    const std::filesystem::path file(*path);
    const std::string name = file.filename().string();
    try {
      if (std::filesystem::is_directory(file)) {
        exit_code = inspect_clip(*path, *dbc);
      } else if (file.extension() == ".dbc") {
        exit_code = inspect_dbc(*path);
      } else if (file.extension() == ".log") {
        exit_code = inspect_candump_log(*path);
      } else if (file.extension() == ".toml") {
        exit_code = inspect_config(*path);
      } else if (name == "meta.json" || name == "splits.json" || file.extension() == ".csv") {
        exit_code = inspect_dataset_file(*path);
      } else {
        exit_code = inspect(*path, *json_only);
      }
    } catch (const config::ConfigError& error) {
      std::fprintf(stderr, "lsre inspect: %s\n", error.what());
      exit_code = 2;
    } catch (const std::exception& error) {
      std::fprintf(stderr, "lsre inspect: %s\n", error.what());
      exit_code = 1;
    }
  });
}

}  // namespace lsre::tools
