// ImageDirectorySource: a camera replayed from a clip's cam/<view>/ folder
// (000000.png, 000001.png, ...; DESIGN.md section 6), in lockstep: each
// next() decodes the following image into the TripleBuffer's write buffer and
// publishes it, for deterministic evaluation. (Paced replay drives next() from
// a thread at the clip's frame times.) Decoding allocates (OpenCV), so it runs
// on the camera's thread, never on the tick.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "lsre/hal/camera_frame.hpp"
#include "lsre/rt/triple_buffer.hpp"

namespace lsre::hal {

class ImageDirectorySource {
 public:
  /// Lists the folder's .png and .jpg images in name order; throws
  /// std::runtime_error naming the folder when it is missing or empty.
  ImageDirectorySource(const std::filesystem::path& directory, int width, int height);

  /// Publishes the next image with capture time `capture_ns`; false at the end.
  /// An image that cannot be read, or has another size, is published with
  /// wrong_size set (and counted), so the tick sees the fault.
  bool next(std::int64_t capture_ns);

  [[nodiscard]] rt::TripleBuffer<CameraFrame>& frames() noexcept { return frames_; }
  [[nodiscard]] std::size_t image_count() const noexcept { return images_.size(); }
  [[nodiscard]] std::size_t unreadable_images() const noexcept { return unreadable_; }

 private:
  std::vector<std::filesystem::path> images_;
  std::size_t position_ = 0;
  std::size_t unreadable_ = 0;
  std::uint64_t sequence_ = 0;
  rt::TripleBuffer<CameraFrame> frames_;
};

}  // namespace lsre::hal
