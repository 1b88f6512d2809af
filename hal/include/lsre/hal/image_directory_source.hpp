// ImageDirectorySource: a camera replayed from a clip's cam/<view>/ folder
// (000000.png, 000001.png, ...; docs/architecture.md section 6), two ways:
//  - lockstep: each next() publishes the following image with the capture
//    time the caller gives, for deterministic evaluation;
//  - paced: capture(), on a CameraThread, publishes image i at the clip's
//    time of frame i after the first capture, as a camera would deliver it.
// Decoding allocates (OpenCV), so it runs on the camera's thread, never on the tick.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "lsre/hal/camera_source.hpp"

namespace lsre::hal {

class ImageDirectorySource : public CameraSource {
 public:
  /// Lists the folder's .png and .jpg images in name order; throws
  /// std::runtime_error naming the folder when it is missing or empty.
  /// Paced at 10 frames per second until pace_at or pace_by says otherwise.
  ImageDirectorySource(const std::filesystem::path& directory, int width, int height);

  /// Lockstep: publishes the next image with capture time `capture_ns`; false
  /// at the end. An image that cannot be read, or has another size, is
  /// published with wrong_size set (and counted), so the tick sees the fault.
  bool next(std::int64_t capture_ns);

  /// Paced: frame i at i / fps seconds. Throws std::invalid_argument unless
  /// fps > 0. Set the pace before a CameraThread starts capturing.
  void pace_at(double frames_per_second);
  /// Paced: frame i at frame_times_s[i] seconds (a clip's labels.csv t_s).
  /// Throws std::invalid_argument naming the folder when there is not one
  /// time per image or the times go backwards.
  void pace_by(const std::vector<double>& frame_times_s);

  /// Paced replay (camera thread): waits for the next frame's time on
  /// CLOCK_MONOTONIC, then publishes it stamped with that time.
  CaptureStatus capture(const std::atomic<bool>& stop) override;

  [[nodiscard]] std::size_t image_count() const noexcept { return images_.size(); }
  /// Any thread.
  [[nodiscard]] std::size_t unreadable_images() const noexcept { return unreadable_.load(std::memory_order_relaxed); }

 private:
  std::filesystem::path directory_;
  std::vector<std::filesystem::path> images_;
  std::vector<std::int64_t> frame_offsets_ns_;  // from the first paced capture
  std::int64_t paced_start_ns_ = 0;
  std::size_t position_ = 0;
  std::atomic<std::size_t> unreadable_{0};
  std::uint64_t sequence_ = 0;
};

}  // namespace lsre::hal
