// RecordingTriggers: when lsred's recorder keeps what it saw. Fed the
// reports one tick at a time, in order, it says which triggers fire on each:
// a change to UNSAFE, a change to FAULT, CAUTION held long, the margin g and
// the value V of opposite signs for long (the monitor unsure whether it is
// now or soon), a margin near zero for long, and an external request (a DDS
// topic, SIGUSR1). A held condition fires once, when it has lasted its time,
// and again only after it has ended. Plain logic, no clock: a duration is a
// number of ticks.
#pragma once

#include <cstdint>
#include <string>

#include "lsre/daemon/tick_report.hpp"

namespace lsre::daemon {

enum RecordingTrigger : std::uint32_t {
  kTriggerUnsafe = 1U << 0,
  kTriggerFault = 1U << 1,
  kTriggerLongCaution = 1U << 2,
  kTriggerDisagreement = 1U << 3,
  kTriggerMarginNearZero = 1U << 4,
  kTriggerExternal = 1U << 5,
};

/// "unsafe,long_caution": the names of the bits set, for logs and file names.
[[nodiscard]] std::string recording_trigger_names(std::uint32_t triggers);

struct RecordingTriggerConfig {
  bool on_unsafe = true;
  bool on_fault = true;
  int caution_ticks = 30;       ///< CAUTION this long fires; 0: off
  int disagreement_ticks = 20;  ///< g and V of opposite signs this long fires; 0: off
  float near_zero_margin = 0.05F;
  int near_zero_ticks = 30;  ///< |g| below near_zero_margin this long fires; 0: off
};

class RecordingTriggers {
 public:
  explicit RecordingTriggers(const RecordingTriggerConfig& config) noexcept : config_(config) {}

  /// The triggers that fire on `report` (the next tick's); `external` adds an
  /// external request made since the previous tick.
  [[nodiscard]] std::uint32_t on_report(const TickReport& report, bool external) noexcept;

 private:
  /// Counts a held condition; true on the tick it reaches `needed` ticks.
  static bool held_for(bool condition, int& run, int needed) noexcept;

  RecordingTriggerConfig config_;
  models::RiskState previous_ = models::RiskState::safe;
  int caution_run_ = 0;
  int disagreement_run_ = 0;
  int near_zero_run_ = 0;
};

}  // namespace lsre::daemon
