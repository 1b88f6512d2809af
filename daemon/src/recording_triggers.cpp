// RecordingTriggers (see recording_triggers.hpp).
#include "lsre/daemon/recording_triggers.hpp"

#include <cmath>

namespace lsre::daemon {

std::string recording_trigger_names(std::uint32_t triggers) {
  static constexpr struct {
    std::uint32_t bit;
    const char* name;
  } kNames[] = {{kTriggerUnsafe, "unsafe"},
                {kTriggerFault, "fault"},
                {kTriggerLongCaution, "long_caution"},
                {kTriggerDisagreement, "disagreement"},
                {kTriggerMarginNearZero, "margin_near_zero"},
                {kTriggerExternal, "external"}};
  std::string names;
  for (const auto& entry : kNames) {
    if ((triggers & entry.bit) == 0) continue;
    if (!names.empty()) names += ',';
    names += entry.name;
  }
  return names;
}

bool RecordingTriggers::held_for(bool condition, int& run, int needed) noexcept {
  if (!condition || needed <= 0) {
    run = 0;
    return false;
  }
  ++run;
  return run == needed;
}

std::uint32_t RecordingTriggers::on_report(const TickReport& report, bool external) noexcept {
  std::uint32_t fired = external ? kTriggerExternal : 0U;
  const models::RiskState state = report.state;
  if (config_.on_unsafe && state == models::RiskState::unsafe && previous_ != models::RiskState::unsafe) {
    fired |= kTriggerUnsafe;
  }
  if (config_.on_fault && state == models::RiskState::fault && previous_ != models::RiskState::fault) {
    fired |= kTriggerFault;
  }
  previous_ = state;
  if (held_for(state == models::RiskState::caution, caution_run_, config_.caution_ticks)) {
    fired |= kTriggerLongCaution;
  }
  // NaN (a FAULT) is neither sign: it ends a disagreement or a near-zero run.
  const bool finite = std::isfinite(report.margin) && std::isfinite(report.value);
  const bool disagree = finite && ((report.margin < 0.0F) != (report.value < 0.0F));
  if (held_for(disagree, disagreement_run_, config_.disagreement_ticks)) fired |= kTriggerDisagreement;
  const bool near_zero = std::isfinite(report.margin) && std::fabs(report.margin) < config_.near_zero_margin;
  if (held_for(near_zero, near_zero_run_, config_.near_zero_ticks)) fired |= kTriggerMarginNearZero;
  return fired;
}

}  // namespace lsre::daemon
