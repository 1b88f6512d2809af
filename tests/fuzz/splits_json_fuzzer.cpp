// A dataset's splits.json, in a dataset folder whose clips exist: refused
// with a runtime_error naming the file, or splits whose clip names are plain
// folder names, each in exactly one of train, val and test, and whose
// categories place every clip where the overall split does.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>

#include "lsre/dataset/splits.hpp"

namespace {

/// The clip folders every seed names, made once (load_splits wants each to exist).
void make_clip_folders(const std::string& folder) {
  for (const char* clip : {"school_bus_indist_0000", "school_bus_indist_0001", "normal_drive_0000",
                           "emergency_vehicle_fewshot_0000", "construction_indist_0000"}) {
    std::filesystem::create_directories(folder + "/" + clip);
  }
}

void check_split_names(const std::vector<std::string>& names) {
  for (const std::string& name : names) {
    if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string folder = "/tmp/lsre_fuzz_dataset_" + std::to_string(getpid());
  static const bool made = (make_clip_folders(folder), true);
  (void)made;
  std::ofstream(folder + "/splits.json", std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  lsre::dataset::DatasetSplits splits;
  try {
    splits = lsre::dataset::load_splits(folder);
  } catch (const std::runtime_error&) {
    return 0;
  }
  std::map<std::string, int> overall;  // clip -> 0 train, 1 val, 2 test, 3 unlabelled
  const auto place = [&](const std::vector<std::string>& names, int split) {
    check_split_names(names);
    for (const std::string& name : names) {
      if (!overall.emplace(name, split).second) std::abort();  // a clip in two splits
    }
  };
  place(splits.all.train, 0);
  place(splits.all.val, 1);
  place(splits.all.test, 2);
  place(splits.all.unlabelled, 3);
  for (const auto& [category, split] : splits.by_category) {
    const auto agrees = [&](const std::vector<std::string>& names, int index) {
      check_split_names(names);
      for (const std::string& name : names) {
        const auto found = overall.find(name);
        if (found == overall.end() || found->second != index) std::abort();
      }
    };
    agrees(split.train, 0);
    agrees(split.val, 1);
    agrees(split.test, 2);
    agrees(split.unlabelled, 3);
  }
  return 0;
}
