// splits.json of a dataset (docs/architecture.md section 6): the clips of train, val and
// test, and the unlabelled drives the world model may also learn from, overall
// and per category ("emergency_vehicle/indist", ...).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace lsre::dataset {

struct Split {
  std::vector<std::string> train, val, test;  ///< clip folder names
  /// Drives whose labels training never reads: stage 1's world model learns
  /// their dynamics, nothing learns their judgement (the labelled training data
  /// stays `train`). Absent from older splits.json files: empty.
  std::vector<std::string> unlabelled;
};

/// The splits of a Split in the order splits.json lists them, with their keys.
inline constexpr std::pair<const char*, std::vector<std::string> Split::*> kSplitMembers[] = {
    {"train", &Split::train}, {"val", &Split::val}, {"test", &Split::test}, {"unlabelled", &Split::unlabelled}};

struct DatasetSplits {
  std::string folder;  ///< the dataset
  Split all;
  std::map<std::string, Split> by_category;
  /// `folder`/`clip`
  [[nodiscard]] std::string clip_path(const std::string& clip) const;
};

/// One clip's place in a dataset.
struct SplitEntry {
  std::string clip;      ///< its folder name
  std::string category;  ///< "school_bus/fewshot"
  std::string split;     ///< "train", "val", "test" or "unlabelled"
};

/// Writes `folder`/splits.json: each split overall and per category, clips in
/// the order of `entries`. Throws std::invalid_argument for a split other than
/// train, val, test or unlabelled, std::runtime_error naming the file when it cannot be written.
void write_splits(const std::string& folder, const std::vector<SplitEntry>& entries);

/// Reads `folder`/splits.json; throws naming the file and key; every clip it
/// names must exist as a folder.
DatasetSplits load_splits(const std::string& folder);

}  // namespace lsre::dataset
