// labels.csv: read or refused with a runtime_error naming the line; what is
// read has frames 0, 1, 2, ... at rising times, and writes back to a file that
// reads the same.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include "lsre/dataset/labels_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/lsre_fuzz_labels_" + std::to_string(getpid()) + ".csv";
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  std::vector<lsre::dataset::FrameLabel> labels;
  try {
    labels = lsre::dataset::read_labels_csv(path);
  } catch (const std::runtime_error&) {
    return 0;
  }
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i].frame != static_cast<int>(i)) std::abort();
    if (i > 0 && !(labels[i].t_s > labels[i - 1].t_s)) std::abort();
  }
  lsre::dataset::write_labels_csv(path, labels);
  const std::vector<lsre::dataset::FrameLabel> again = lsre::dataset::read_labels_csv(path);
  if (again.size() != labels.size()) std::abort();
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (again[i].gt_unsafe != labels[i].gt_unsafe || again[i].teacher_unsafe != labels[i].teacher_unsafe ||
        again[i].key_frame != labels[i].key_frame) {
      std::abort();
    }
  }
  return 0;
}
