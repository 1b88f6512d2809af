// Camera frames' statistics and health (see camera_frame.hpp, camera_health.hpp).
#include "lsre/hal/camera_health.hpp"

namespace lsre::hal {

void CameraFrame::summarise() noexcept {
  // FNV-1a over 64-bit words: cheap, and any pixel change alters it.
  std::uint64_t hash = 1469598103934665603ULL;
  std::uint64_t sum = 0;
  for (std::uint8_t value : pixels) {
    hash = (hash ^ value) * 1099511628211ULL;
    sum += value;
  }
  content_hash = hash;
  mean_level =
      pixels.empty() ? 0.0F : static_cast<float>(static_cast<double>(sum) / static_cast<double>(pixels.size()));
}

std::uint32_t CameraHealth::check(const CameraFrame& frame, std::int64_t now_ns) noexcept {
  if (frame.capture_ns == 0) return kCameraNoFrame;
  std::uint32_t faults = 0;
  if (now_ns - frame.capture_ns > limits_.stale_after_ns) faults |= kCameraStale;
  if (frame.wrong_size) return faults | kCameraWrongSize;  // its pixels say nothing
  if (frame.sequence != last_sequence_) {
    identical_frames_ = frame.content_hash == last_hash_ ? identical_frames_ + 1 : 0;
    last_sequence_ = frame.sequence;
    last_hash_ = frame.content_hash;
  }
  if (identical_frames_ + 1 >= limits_.frozen_after_frames) faults |= kCameraFrozen;
  if (frame.mean_level < limits_.black_below) faults |= kCameraBlack;
  if (frame.mean_level > limits_.saturated_above) faults |= kCameraSaturated;
  return faults;
}

}  // namespace lsre::hal
