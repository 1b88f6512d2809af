// SensorInputs (see sensor_inputs.hpp).
#include "lsre/daemon/sensor_inputs.hpp"

#include <algorithm>
#include <stdexcept>

#include "lsre/daemon/fault_flags.hpp"

namespace lsre::daemon {
namespace {

constexpr float kNanosecondsPerMillisecond = 1e6F;

std::uint32_t camera_kind_faults(std::uint32_t camera_faults) noexcept {
  std::uint32_t faults = 0;
  if ((camera_faults & hal::kCameraNoFrame) != 0) faults |= kFaultCameraNoFrame;
  if ((camera_faults & hal::kCameraStale) != 0) faults |= kFaultCameraStale;
  if ((camera_faults & hal::kCameraFrozen) != 0) faults |= kFaultCameraFrozen;
  if ((camera_faults & (hal::kCameraBlack | hal::kCameraSaturated)) != 0) faults |= kFaultCameraExposure;
  if ((camera_faults & hal::kCameraWrongSize) != 0) faults |= kFaultCameraWrongSize;
  return faults;
}

}  // namespace

SensorInputs::SensorInputs(SensorSources sources, const hal::CameraHealthLimits& camera_limits,
                           std::int64_t ego_timeout_ns)
    : sources_(std::move(sources)),
      camera_health_(sources_.cameras.size(), hal::CameraHealth(camera_limits)),
      ego_timeout_ns_(ego_timeout_ns) {
  if (sources_.cameras.empty() || sources_.cameras.size() > kViewCount) {
    throw std::invalid_argument("sensor inputs: 1 to 4 cameras are needed, got " +
                                std::to_string(sources_.cameras.size()));
  }
  if (std::find(sources_.cameras.begin(), sources_.cameras.end(), nullptr) != sources_.cameras.end() ||
      sources_.ego == nullptr) {
    throw std::invalid_argument("sensor inputs: a camera or the ego state is missing");
  }
}

void SensorInputs::take(std::int64_t now_ns, SensorSnapshot& snapshot) noexcept {
  snapshot.faults = 0;
  take_cameras(now_ns, snapshot);
  take_ego(now_ns, snapshot);
  if (sources_.can_bus != nullptr) {
    if (sources_.can_bus->bus_off.load(std::memory_order_relaxed)) snapshot.faults |= kFaultCanBusOff;
    if (!sources_.can_bus->connected.load(std::memory_order_relaxed)) snapshot.faults |= kFaultCanDisconnected;
  }
}

void SensorInputs::take_cameras(std::int64_t now_ns, SensorSnapshot& snapshot) noexcept {
  snapshot.view_count = sources_.cameras.size();
  for (std::size_t view = 0; view < snapshot.view_count; ++view) {
    rt::TripleBuffer<hal::CameraFrame>& buffer = *sources_.cameras[view];
    buffer.update();  // the newest published frame, if there is a new one; else the last one
    const hal::CameraFrame& frame = buffer.read_buffer();
    const std::uint32_t faults = camera_health_[view].check(frame, now_ns);
    snapshot.views[view] = frame.pixels.data();
    snapshot.camera_faults[view] = faults;
    snapshot.camera_sequence[view] = frame.wrong_size ? 0 : frame.sequence;
    snapshot.camera_age_ms[view] =
        frame.capture_ns == 0 ? -1.0F : static_cast<float>(now_ns - frame.capture_ns) / kNanosecondsPerMillisecond;
    if (faults != 0) snapshot.faults |= (kFaultCameraFront << view) | camera_kind_faults(faults);
  }
}

void SensorInputs::take_ego(std::int64_t now_ns, SensorSnapshot& snapshot) noexcept {
  // A few attempts: the CAN thread writes at most every frame, far less often than it takes to copy.
  const std::optional<hal::EgoState> state = sources_.ego->try_load(8);
  if (!state) {
    snapshot.faults |= kFaultSensorSnapshot;
    snapshot.ego_age_ms = -1.0F;
    return;
  }
  const hal::EgoCheck check = hal::check_ego_state(*state, now_ns, ego_timeout_ns_);
  if (check.stale != 0) snapshot.faults |= kFaultEgoStale;
  if (check.out_of_range != 0) snapshot.faults |= kFaultEgoOutOfRange;
  std::int64_t oldest = now_ns;
  for (std::size_t i = 0; i < hal::kEgoQuantityCount; ++i) oldest = std::min(oldest, state->received_ns[i]);
  snapshot.ego_age_ms = oldest == 0 ? -1.0F : static_cast<float>(now_ns - oldest) / kNanosecondsPerMillisecond;
  for (std::size_t i = 0; i < snapshot.ego.size(); ++i) snapshot.ego[i] = static_cast<float>(state->values[i]);
  snapshot.action[0] =
      static_cast<float>(state->values[static_cast<std::size_t>(hal::EgoQuantity::acceleration_command)]);
  snapshot.action[1] = static_cast<float>(state->values[static_cast<std::size_t>(hal::EgoQuantity::steering_command)]);
}

}  // namespace lsre::daemon
