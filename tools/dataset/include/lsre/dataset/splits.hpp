// splits.json of a dataset (docs/architecture.md section 6): the clips of train, val and
// test, overall and per category ("emergency_vehicle/indist", ...).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace lsre::dataset {

struct Split {
  std::vector<std::string> train, val, test;  ///< clip folder names
};

struct DatasetSplits {
  std::string folder;  ///< the dataset
  Split all;
  std::map<std::string, Split> by_category;
  /// `folder`/`clip`
  [[nodiscard]] std::string clip_path(const std::string& clip) const;
};

/// Reads `folder`/splits.json; throws naming the file and key; every clip it
/// names must exist as a folder.
DatasetSplits load_splits(const std::string& folder);

}  // namespace lsre::dataset
