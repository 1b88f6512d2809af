// splits.json (see splits.hpp).
#include "lsre/dataset/splits.hpp"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace lsre::dataset {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> clips_of(const nlohmann::json& split, const char* key, const std::string& where,
                                  const std::string& folder) {
  std::vector<std::string> clips;
  if (!split.contains(key)) return clips;
  if (!split[key].is_array()) throw std::runtime_error(where + "." + key + ": expected a list of clip names");
  for (const nlohmann::json& clip : split[key]) {
    if (!clip.is_string()) throw std::runtime_error(where + "." + key + ": expected clip names (strings)");
    const std::string name = clip.get<std::string>();
    if (!fs::is_directory(fs::path(folder) / name)) {
      throw std::runtime_error(where + "." + key + ": clip \"" + name + "\" is not a folder of the dataset");
    }
    clips.push_back(name);
  }
  return clips;
}

Split split_of(const nlohmann::json& split, const std::string& where, const std::string& folder) {
  return {clips_of(split, "train", where, folder), clips_of(split, "val", where, folder),
          clips_of(split, "test", where, folder)};
}

}  // namespace

std::string DatasetSplits::clip_path(const std::string& clip) const { return (fs::path(folder) / clip).string(); }

DatasetSplits load_splits(const std::string& folder) {
  const std::string file = (fs::path(folder) / "splits.json").string();
  std::ifstream stream(file);
  if (!stream) throw std::runtime_error(file + ": cannot open (a dataset needs splits.json)");
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(stream);
  } catch (const nlohmann::json::parse_error& error) {
    throw std::runtime_error(file + ": not JSON (" + error.what() + ")");
  }
  DatasetSplits splits;
  splits.folder = folder;
  splits.all = split_of(json, file, folder);
  if (json.contains("by_category")) {
    for (const auto& [category, split] : json["by_category"].items()) {
      splits.by_category[category] = split_of(split, file + ": by_category." + category, folder);
    }
  }
  return splits;
}

}  // namespace lsre::dataset
