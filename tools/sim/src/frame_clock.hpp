// How the simulator's 50 Hz steps fall into frames: shared by the clip
// writer and the counterfactual branches, so that a branch judges its frames
// at the very times the clip's labels were judged.
#pragma once

#include <algorithm>
#include <cmath>

namespace lsre::sim {

inline constexpr double kCanPeriod = 0.02;  // 50 Hz: one world step per CAN frame

struct FrameClock {
  int steps_per_frame = 1;
  double dt = kCanPeriod;  ///< seconds per step
};

/// The steps of one frame at `fps` frames per second.
[[nodiscard]] inline FrameClock frame_clock(double fps) noexcept {
  const int steps = std::max(1, static_cast<int>(std::lround(1.0 / (fps * kCanPeriod))));
  return {steps, 1.0 / (fps * steps)};
}

}  // namespace lsre::sim
