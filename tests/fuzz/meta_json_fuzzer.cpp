// A clip's meta.json: a ClipMeta or a runtime_error naming the file; what is
// accepted has a positive frame count and fps, plain unique camera names and
// events inside the clip.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>

#include "lsre/dataset/clip.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string folder = "/tmp/lsre_fuzz_clip_" + std::to_string(getpid());
  static const bool made = std::filesystem::create_directories(folder) || true;
  (void)made;
  std::ofstream(folder + "/meta.json", std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  lsre::dataset::ClipMeta meta;
  try {
    meta = lsre::dataset::load_clip_meta(folder);
  } catch (const std::runtime_error&) {
    return 0;
  }
  if (meta.frames <= 0 || !(meta.fps > 0.0)) std::abort();
  std::set<std::string> views;
  for (const std::string& view : meta.views) {
    if (view.empty() || view == ".." || view.find('/') != std::string::npos || !views.insert(view).second) {
      std::abort();
    }
  }
  for (const lsre::dataset::ClipEvent& event : meta.events) {
    if (!(event.end_s > event.onset_s) || event.onset_s < 0.0) std::abort();
  }
  return 0;
}
