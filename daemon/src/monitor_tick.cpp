// MonitorTick (see monitor_tick.hpp).
#include "lsre/daemon/monitor_tick.hpp"

#include <algorithm>
#include <limits>

namespace lsre::daemon {

TickReport MonitorTick::run(std::uint64_t tick, std::int64_t now_ns, std::int64_t rollout_deadline_ns) noexcept {
  inputs_.take(now_ns, snapshot_);
  TickReport report;
  report.tick = tick;
  report.camera_age_ms = snapshot_.camera_age_ms;
  report.camera_faults = snapshot_.camera_faults;
  report.ego_age_ms = snapshot_.ego_age_ms;
  if (snapshot_.faults != 0) {
    constexpr float kNotAvailable = std::numeric_limits<float>::quiet_NaN();
    report.state = models::RiskState::fault;
    report.faults = snapshot_.faults;
    report.margin = kNotAvailable;
    report.value = kNotAvailable;
    report.risk = 1.0F;
    reset_before_next_step_ = true;
    return report;
  }
  if (reset_before_next_step_) {
    monitor_.reset();
    reset_before_next_step_ = false;
    warm_up_left_ = kWarmUpTicks;
  }
  models::Observation observation;
  observation.views = std::span<const std::uint8_t* const>(snapshot_.views.data(), snapshot_.view_count);
  observation.ego = snapshot_.ego;
  observation.action = snapshot_.action;
  observation.rollout_deadline_ns = rollout_deadline_ns;
  const models::RiskReport risk = monitor_.step(observation);
  report.margin = risk.margin;
  report.value = risk.value;
  report.risk = risk.risk;
  report.state = risk.state;
  report.early_warning = risk.warning;
  if (warm_up_left_ > 0) {
    --warm_up_left_;
    if (report.state == models::RiskState::safe) report.state = models::RiskState::caution;
  }
  report.faults = risk.faults;
  report.rollout_steps = static_cast<std::uint16_t>(std::clamp(risk.steps, 0, 65535));
  report.rollout_cut_short = risk.rollout_cut_short;
  report.counterfactual_count = static_cast<std::uint8_t>(risk.counterfactual_count);
  report.counterfactual_values = risk.counterfactual_values;
  return report;
}

}  // namespace lsre::daemon
