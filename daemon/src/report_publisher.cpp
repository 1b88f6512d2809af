// ReportPublisher (see report_publisher.hpp).
#include "lsre/daemon/report_publisher.hpp"

#include <cstdio>
#include <ctime>
#include <limits>
#include <string>

#include "lsre/daemon/fault_flags.hpp"
#include "lsre/daemon/log.hpp"
#include "lsre/rt/interruptible_sleep.hpp"
#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::daemon {
namespace {

constexpr std::int64_t kHealthPeriodNs = 1'000'000'000;
constexpr std::int64_t kPollNs = 2'000'000;  // how soon a report is published after the tick hands it over

}  // namespace

ReportPublisher::ReportPublisher(PublisherOutputs outputs, std::int64_t period_ns, HealthSource health)
    : outputs_(std::move(outputs)),
      period_ns_(period_ns),
      health_(std::move(health)),
      encoder_(outputs_.can_id, outputs_.can_data_id) {}

void ReportPublisher::run(const std::atomic<bool>& stop, rt::Heartbeat* heartbeat,
                          const std::function<void()>& between_passes) {
  next_health_ns_ = rt::monotonic_now_ns() + kHealthPeriodNs;
  for (;;) {
    if (heartbeat != nullptr) heartbeat->beat();
    if (between_passes) between_passes();
    TickReport report;
    bool any = false;
    while (ring_.try_pop(report)) {
      publish(report);
      any = true;
    }
    const std::int64_t now = rt::monotonic_now_ns();
    if (!any) publish_stall_report_if_due(now);
    if (now >= next_health_ns_) {
      publish_health();
      next_health_ns_ = now + kHealthPeriodNs;
    }
    if (stop.load(std::memory_order_relaxed)) {
      while (ring_.try_pop(report)) publish(report);  // what the last ticks handed over
      return;
    }
    rt::sleep_unless_stopped(kPollNs, stop, kPollNs);
  }
}

void ReportPublisher::publish(const TickReport& report) {
  if (outputs_.dds != nullptr && !outputs_.dds->publish(report)) {
    counters_.dds_failures.fetch_add(1, std::memory_order_relaxed);
  }
  if (outputs_.can != nullptr) {
    const hal::CanFrame frame =
        encoder_.encode({report.state, report.early_warning, report.margin, report.value, report.risk, report.faults,
                         report.rollout_cut_short, report.deadline_missed});
    if (outputs_.can->send(frame, outputs_.can_send_timeout_ns) != hal::CanSendStatus::sent) {
      counters_.can_failures.fetch_add(1, std::memory_order_relaxed);
    }
  }
  if (outputs_.on_report) outputs_.on_report(report);
  counters_.reports.fetch_add(1, std::memory_order_relaxed);
  if ((report.faults & kFaultTickStalled) == 0) {
    stall_tick_ = std::max(stall_tick_, report.tick);
    last_report_ = report;
    last_report_ns_ = rt::monotonic_now_ns();
  }
  log_state_change(report);
}

void ReportPublisher::publish_stall_report_if_due(std::int64_t now_ns) {
  if (!tick_stalled_.load(std::memory_order_relaxed) || now_ns - last_report_ns_ < period_ns_) return;
  // The tick has not reported for a period and the watchdog says it is stuck:
  // say FAULT ourselves, so nobody reads the last SAFE as current.
  TickReport stalled = last_report_;
  stalled.tick = ++stall_tick_;  // a new report, not a repeat of the last one
  stalled.stamp_ns = rt::realtime_now_ns();
  stalled.counterfactual_count = 0;
  stalled.rollout_steps = 0;
  stalled.latency_us = 0;
  stalled.state = models::RiskState::fault;
  stalled.early_warning = true;
  stalled.faults |= kFaultTickStalled;
  stalled.margin = std::numeric_limits<float>::quiet_NaN();
  stalled.value = std::numeric_limits<float>::quiet_NaN();
  stalled.risk = 1.0F;
  publish(stalled);
  counters_.stall_reports.fetch_add(1, std::memory_order_relaxed);
  last_report_ns_ = now_ns;  // the next one a period later
}

void ReportPublisher::publish_health() {
  if (outputs_.dds == nullptr || !health_) return;
  if (!outputs_.dds->publish(health_(last_report_))) counters_.dds_failures.fetch_add(1, std::memory_order_relaxed);
}

void ReportPublisher::log_state_change(const TickReport& report) {
  if (logged_anything_ && report.state == logged_state_ && report.early_warning == logged_warning_ &&
      report.faults == logged_faults_)
    return;
  char line[192];
  std::snprintf(line, sizeof(line), "tick %llu: %s%s (faults 0x%05X, margin %.3f, value %.3f, risk %.2f)",
                static_cast<unsigned long long>(report.tick), risk_state_name(report.state),
                report.early_warning && report.state != models::RiskState::fault ? ", early warning" : "",
                report.faults, static_cast<double>(report.margin), static_cast<double>(report.value),
                static_cast<double>(report.risk));
  log(report.state == models::RiskState::fault ? LogLevel::warning : LogLevel::info, line);
  logged_state_ = report.state;
  logged_warning_ = report.early_warning;
  logged_faults_ = report.faults;
  logged_anything_ = true;
}

}  // namespace lsre::daemon
