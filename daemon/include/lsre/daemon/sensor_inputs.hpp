// SensorInputs: what the tick reads from hal/ and how it judges it. Per tick
// it takes the newest frame of every camera (TripleBuffer), the ego state
// (Seqlock) and the CAN bus state, checks each (camera health, ego
// timeouts and ranges, bus-off) and turns every problem into a DaemonFault
// bit. No allocation, no lock, no exception: it runs on the 100 ms path.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "lsre/daemon/tick_report.hpp"
#include "lsre/hal/camera_frame.hpp"
#include "lsre/hal/camera_health.hpp"
#include "lsre/hal/can_receiver.hpp"
#include "lsre/hal/ego_state.hpp"
#include "lsre/rt/seqlock.hpp"
#include "lsre/rt/triple_buffer.hpp"

namespace lsre::daemon {

/// Where the inputs are; the owners (camera sources, the CAN decoder) outlive SensorInputs.
struct SensorSources {
  std::vector<rt::TripleBuffer<hal::CameraFrame>*> cameras;  ///< in the model's view order
  const rt::Seqlock<hal::EgoState>* ego = nullptr;
  const hal::CanBusHealth* can_bus = nullptr;  ///< null for a replayed bus
};

/// One tick's inputs: pointers into the cameras' read buffers (valid until
/// the next take()), the model's ego state and action, and what is wrong.
struct SensorSnapshot {
  std::array<const std::uint8_t*, kViewCount> views{};
  std::size_t view_count = 0;
  std::array<float, 4> ego{};     ///< speed, acceleration, yaw rate, steering (the model's order)
  std::array<float, 2> action{};  ///< acceleration command, steering command
  std::uint32_t faults = 0;       ///< DaemonFault bits; 0: every input is fresh and sane
  std::array<float, kViewCount> camera_age_ms{-1.0F, -1.0F, -1.0F, -1.0F};
  std::array<std::uint32_t, kViewCount> camera_faults{};
  std::array<std::uint64_t, kViewCount> camera_sequence{};  ///< each view's frame number; 0: none yet
  float ego_age_ms = -1.0F;
};

class SensorInputs {
 public:
  /// Throws std::invalid_argument for no cameras, more than four, or no ego state.
  SensorInputs(SensorSources sources, const hal::CameraHealthLimits& camera_limits, std::int64_t ego_timeout_ns);

  /// The newest inputs, checked at `now_ns` (the sources' clock: CLOCK_MONOTONIC
  /// live, the log's clock in lockstep replay).
  void take(std::int64_t now_ns, SensorSnapshot& snapshot) noexcept;

 private:
  void take_cameras(std::int64_t now_ns, SensorSnapshot& snapshot) noexcept;
  void take_ego(std::int64_t now_ns, SensorSnapshot& snapshot) noexcept;

  SensorSources sources_;
  std::vector<hal::CameraHealth> camera_health_;
  std::int64_t ego_timeout_ns_;
};

}  // namespace lsre::daemon
