// splits.json (see splits.hpp).
#include "lsre/dataset/splits.hpp"

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "lsre/dataset/json_file.hpp"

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
    if (name.empty() || name == "." || name == ".." || name.find_first_of("/\\") != std::string::npos ||
        name.find('\0') != std::string::npos) {
      throw std::runtime_error(where + "." + key + ": \"" + name + "\" is not a clip folder name of the dataset");
    }
    if (!fs::is_directory(fs::path(folder) / name)) {
      throw std::runtime_error(where + "." + key + ": clip \"" + name + "\" is not a folder of the dataset");
    }
    clips.push_back(name);
  }
  return clips;
}

/// A clip folder (one with a meta.json) that no split names would be left
/// out of training and evaluation without a word.
void refuse_clips_in_no_split(const std::string& folder, const std::map<std::string, std::string>& split_of_clip,
                              const std::string& file) {
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    if (!entry.is_directory() || !fs::exists(entry.path() / "meta.json")) continue;
    const std::string name = entry.path().filename().string();
    if (split_of_clip.count(name) == 0) {
      throw std::runtime_error(file + ": clip \"" + name +
                               "\" is in no split (add it to train, val, test or unlabelled, or move it out of the "
                               "dataset)");
    }
  }
}

Split split_of(const nlohmann::json& split, const std::string& where, const std::string& folder) {
  Split clips;
  for (const auto& [key, member] : kSplitMembers) clips.*member = clips_of(split, key, where, folder);
  return clips;
}

bool is_split_name(const std::string& name) {
  for (const auto& [key, member] : kSplitMembers) {
    if (name == key) return true;
  }
  return false;
}

}  // namespace

std::string DatasetSplits::clip_path(const std::string& clip) const { return (fs::path(folder) / clip).string(); }

DatasetSplits load_splits(const std::string& folder) {
  const std::string file = (fs::path(folder) / "splits.json").string();
  const nlohmann::json json = read_json_file(file, "(a dataset needs splits.json; lsre sim dataset writes one)");
  if (!json.is_object()) throw std::runtime_error(file + ": expected an object with train, val and test");
  for (const auto& [key, value] : json.items()) {
    if (!is_split_name(key) && key != "by_category") {
      throw std::runtime_error(file + ": unknown key \"" + key +
                               "\" (expected train, val, test, unlabelled, by_category)");
    }
  }
  DatasetSplits splits;
  splits.folder = folder;
  splits.all = split_of(json, file, folder);
  // A clip in two splits would leak training data into validation or test.
  std::map<std::string, std::string> split_of_clip;
  for (const auto& [name, member] : kSplitMembers) {
    for (const std::string& clip : splits.all.*member) {
      const auto [place, inserted] = split_of_clip.emplace(clip, name);
      if (!inserted) {
        throw std::runtime_error(file + ": clip \"" + clip + "\" is listed in " + place->second + " and in " + name);
      }
    }
  }
  refuse_clips_in_no_split(folder, split_of_clip, file);
  if (json.contains("by_category")) {
    if (!json["by_category"].is_object()) throw std::runtime_error(file + ": by_category must be an object");
    for (const auto& [category, split] : json["by_category"].items()) {
      const std::string where = file + ": by_category." + category;
      splits.by_category[category] = split_of(split, where, folder);
      const Split& of_category = splits.by_category[category];
      for (const auto& [name, member] : kSplitMembers) {
        for (const std::string& clip : of_category.*member) {
          const auto place = split_of_clip.find(clip);
          if (place == split_of_clip.end() || place->second != name) {
            throw std::runtime_error(where + "." + name + ": clip \"" + clip + "\" is in " +
                                     (place == split_of_clip.end() ? std::string("no split") : place->second) +
                                     " overall");
          }
        }
      }
    }
  }
  return splits;
}

void write_splits(const std::string& folder, const std::vector<SplitEntry>& entries) {
  const auto empty_split = [] {
    nlohmann::json split = nlohmann::json::object();
    for (const auto& [key, member] : kSplitMembers) split[key] = nlohmann::json::array();
    return split;
  };
  nlohmann::json splits = empty_split();
  splits["by_category"] = nlohmann::json::object();
  for (const SplitEntry& entry : entries) {
    if (!is_split_name(entry.split)) {
      throw std::invalid_argument(entry.clip + ": split \"" + entry.split + "\" is not train, val, test or unlabelled");
    }
    splits[entry.split].push_back(entry.clip);
    nlohmann::json& by_category = splits["by_category"][entry.category];
    if (by_category.is_null()) by_category = empty_split();
    by_category[entry.split].push_back(entry.clip);
  }
  const fs::path path = fs::path(folder) / "splits.json";
  std::ofstream file(path);
  file << splits.dump(2) << "\n";
  file.close();
  if (!file) throw std::runtime_error(path.string() + ": write failed");
}

}  // namespace lsre::dataset
