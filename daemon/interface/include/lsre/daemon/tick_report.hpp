// TickReport and HealthReport: what the tick and the health collector hand to
// the publishers, in lsre's own types. The DDS messages (idl/) and the CAN
// frame are filled from these on the publisher thread, so the tick never
// sees a middleware type. TickReport is trivially copyable: it crosses
// threads through an SpscRing.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "lsre/models/monitor.hpp"

namespace lsre::daemon {

inline constexpr std::size_t kViewCount = 4;

/// SAFE, CAUTION, UNSAFE or FAULT: the names logs and `lsre monitor` show.
[[nodiscard]] constexpr const char* risk_state_name(models::RiskState state) noexcept {
  switch (state) {
    case models::RiskState::safe:
      return "SAFE";
    case models::RiskState::caution:
      return "CAUTION";
    case models::RiskState::unsafe:
      return "UNSAFE";
    case models::RiskState::fault:
      return "FAULT";
  }
  return "?";
}

struct TickReport {
  std::int64_t stamp_ns = 0;  ///< CLOCK_REALTIME when the tick took its inputs
  std::uint64_t tick = 0;
  float margin = 0.0F;
  float value = 0.0F;
  float risk = 1.0F;
  models::RiskState state = models::RiskState::fault;
  bool early_warning = true;  ///< unsafe within the horizon (V_t's band); on whenever the state is FAULT
  std::uint32_t faults = 0;   ///< DaemonFault and MonitorFault bits
  std::uint16_t rollout_steps = 0;
  bool rollout_cut_short = false;
  std::uint8_t counterfactual_count = 0;
  std::array<float, models::kMaxCounterfactualPlans> counterfactual_values{};
  std::uint32_t latency_us = 0;  ///< tick start to report ready
  std::uint64_t deadline_misses = 0;
  bool deadline_missed = false;  ///< the previous tick missed its deadline
  // what the tick found about its inputs, for the health topic
  std::array<float, kViewCount> camera_age_ms{-1.0F, -1.0F, -1.0F, -1.0F};  ///< -1: no frame yet
  std::array<std::uint32_t, kViewCount> camera_faults{};                    ///< hal::CameraFault bits
  float ego_age_ms = -1.0F;  ///< the oldest ego quantity's age; -1: one was never received
};

struct HealthReport {
  std::int64_t stamp_ns = 0;  ///< CLOCK_REALTIME
  std::uint64_t ticks = 0;
  std::uint64_t deadline_misses = 0;
  std::uint64_t overruns = 0;
  std::uint64_t rollouts_cut_short = 0;
  float latency_median_ms = 0.0F;
  float latency_p99_ms = 0.0F;
  float latency_max_ms = 0.0F;
  std::array<float, kViewCount> camera_age_ms{-1.0F, -1.0F, -1.0F, -1.0F};
  std::array<std::uint32_t, kViewCount> camera_faults{};
  float ego_age_ms = -1.0F;
  std::uint32_t fault_flags = 0;
  std::uint64_t can_frames = 0;
  std::uint64_t can_error_frames = 0;
  std::uint64_t can_bus_off_events = 0;
  std::uint64_t can_dropped_frames = 0;
  std::uint64_t can_reconnects = 0;
  bool watchdog_tripped = false;
  std::uint64_t recordings_written = 0;
  std::uint64_t recordings_dropped = 0;
  std::string model_id;
  std::string engine;
};

}  // namespace lsre::daemon
