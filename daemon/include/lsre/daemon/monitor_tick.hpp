// MonitorTick: the work of one tick, without the clock that drives it: take
// the sensor inputs, check them, run Monitor::step when they are sound, and
// build the report. lsred's 100 ms task and `lsred --replay --lockstep` both
// call it, so the two give the same reports for the same inputs. When an
// input is missing or broken the report is FAULT with the reason bits and
// the model is not stepped (it would filter garbage into its latent state);
// the model starts over from a reset once the inputs are sound again. For
// the first ticks after a start or a reset the latent state is still
// settling: those reports are at least CAUTION, never SAFE.
// run() allocates nothing, locks nothing and throws nothing.
#pragma once

#include <cstdint>

#include "lsre/daemon/sensor_inputs.hpp"
#include "lsre/daemon/tick_report.hpp"
#include "lsre/models/monitor.hpp"

namespace lsre::daemon {

class MonitorTick {
 public:
  MonitorTick(models::Monitor& monitor, SensorInputs& inputs) noexcept : monitor_(monitor), inputs_(inputs) {}

  /// One tick numbered `tick` at `now_ns` (the sources' clock). The rollout
  /// stops by `rollout_deadline_ns` on CLOCK_MONOTONIC (0: the full horizon).
  /// Stamp and latency are the caller's to fill in.
  TickReport run(std::uint64_t tick, std::int64_t now_ns, std::int64_t rollout_deadline_ns) noexcept;

  /// The inputs the last run() took (the frames' sequence numbers, for the recorder).
  [[nodiscard]] const SensorSnapshot& last_inputs() const noexcept { return snapshot_; }

 private:
  models::Monitor& monitor_;
  SensorInputs& inputs_;
  SensorSnapshot snapshot_;
  bool reset_before_next_step_ = false;
  int warm_up_left_ = kWarmUpTicks;

 public:
  /// Ticks after a start or reset whose SAFE is reported as CAUTION.
  static constexpr int kWarmUpTicks = 5;
};

}  // namespace lsre::daemon
