// Camera health: what the tick checks about the newest frame of each camera
// before trusting it. Each fault is its own flag; any of them makes the
// report FAULT (docs/architecture.md section 8), never SAFE.
#pragma once

#include <cstdint>

#include "lsre/hal/camera_frame.hpp"

namespace lsre::hal {

enum CameraFault : std::uint32_t {
  kCameraNoFrame = 1U << 0,    ///< nothing received yet
  kCameraStale = 1U << 1,      ///< newest frame older than the limit
  kCameraFrozen = 1U << 2,     ///< identical content for too many frames
  kCameraBlack = 1U << 3,      ///< mean level below the black limit
  kCameraSaturated = 1U << 4,  ///< mean level above the saturation limit
  kCameraWrongSize = 1U << 5,  ///< not the configured size
};

struct CameraHealthLimits {
  std::int64_t stale_after_ns = 250'000'000;  ///< 2.5 frame periods at 10 Hz
  int frozen_after_frames = 5;                ///< identical frames in a row
  float black_below = 8.0F;
  float saturated_above = 247.0F;
};

/// Tracks one camera across frames (for the frozen check); the tick owns one per camera.
class CameraHealth {
 public:
  explicit CameraHealth(const CameraHealthLimits& limits = {}) noexcept : limits_(limits) {}

  /// The fault flags for `frame`, the camera's newest, at time `now_ns`. Call
  /// once per tick; a frame seen again (same sequence) does not count as frozen.
  std::uint32_t check(const CameraFrame& frame, std::int64_t now_ns) noexcept;

 private:
  CameraHealthLimits limits_;
  std::uint64_t last_sequence_ = 0;
  std::uint64_t last_hash_ = 0;
  int identical_frames_ = 0;
};

}  // namespace lsre::hal
