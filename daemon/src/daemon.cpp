// Daemon (see daemon.hpp): starting, ticking, running and stopping the parts
// that daemon_parts.cpp opens.
#include "lsre/daemon/daemon.hpp"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "daemon_parts.hpp"
#include "lsre/config/config_error.hpp"
#include "lsre/daemon/fault_flags.hpp"
#include "lsre/daemon/log.hpp"
#include "lsre/rt/monotonic_clock.hpp"
#include "lsre/rt/process_setup.hpp"

namespace lsre::daemon {
namespace {

constexpr std::int64_t kPublisherStallNs = 2'000'000'000;

}  // namespace

Daemon::Daemon(const DaemonConfig& config, DaemonOptions options) : parts_(std::make_unique<Parts>()) {
  Parts& parts = *parts_;
  parts.config = config;
  parts.options = std::move(options);
  set_log_level(log_level_named(config.logging.level));
  parts.model = load_checked_model(config, parts.model_id);
  const models::ModelArchitecture& architecture = parts.model.metadata.architecture;
  if (architecture.ego_dim != 4 || architecture.action_dim != 2) {
    throw config::ConfigError(config.model.path + ": the model takes " + std::to_string(architecture.ego_dim) +
                      " ego values and " + std::to_string(architecture.action_dim) +
                      " action values; lsred supplies 4 (speed, acceleration, yaw rate, steering) and 2 (commands)");
  }
  parts.open_cameras();
  parts.open_can();
  parts.open_outputs();
  parts.open_recorder();

  SensorSources sources;
  for (auto& camera : parts.cameras) sources.cameras.push_back(&camera->frames());
  sources.ego = &parts.ego->state();
  sources.can_bus = parts.can_receiver ? &parts.can_receiver->health() : nullptr;
  parts.inputs = std::make_unique<SensorInputs>(sources, config.camera_health, config.can.timeout_ns);
  parts.monitor_tick = std::make_unique<MonitorTick>(*parts.monitor, *parts.inputs);
  parts.task = std::make_unique<rt::PeriodicTask>(rt::PeriodicTaskConfig{config.tick.period_ns, config.tick.budget_ns});
  if (parts.can_replay) parts.lockstep_start_ns = parts.can_replay->first_log_time_ns();
  if (parts.options.lockstep_start_ns != 0) parts.lockstep_start_ns = parts.options.lockstep_start_ns;
  if (!parts.engine_note.empty()) log(LogLevel::info, parts.engine_note);
  if (const models::CpuEngine* engine = parts.monitor->cpu_engine(); engine != nullptr) log_engine_memory(*engine);
  log(LogLevel::info, "model " + parts.model_id + ", " + std::to_string(parts.cameras.size()) + " cameras, CAN " +
                          config.can.interface);
}

Daemon::~Daemon() {
  try {
    stop();
  } catch (...) {  // a destructor must not throw; stop() logs what failed
  }
}

void Daemon::request_stop() noexcept {
  stop_requested_.store(true, std::memory_order_relaxed);
  if (parts_->task) parts_->task->request_stop();
}

void Daemon::request_recording() noexcept {
  if (parts_->recorder) parts_->recorder->request();
}

void Daemon::start() {
  Parts& parts = *parts_;
  // Warm-up: the first DDS writes allocate; they happen here, not on the tick.
  TickReport starting;
  starting.stamp_ns = rt::realtime_now_ns();
  starting.faults = kFaultNotRunning;
  starting.margin = starting.value = std::numeric_limits<float>::quiet_NaN();
  parts.publisher->publish(starting);
  parts.publisher->publish_health();

  parts.started = true;  // before any thread exists: stop() joins whatever was started if a later step throws
  const bool watchdog_systemd = parts.config.watchdog.systemd && !parts.options.lockstep;
  std::uint64_t watchdog_usec = 0;
  if (watchdog_systemd && sd_watchdog_enabled(0, &watchdog_usec) > 0) {
    parts.keep_alive_interval_ns = static_cast<std::int64_t>(watchdog_usec) * 1000 / 3;  // three pings a period
  }
  parts.watchdog = std::make_unique<rt::Watchdog>(
      rt::WatchdogConfig{},
      [this](std::string_view task, rt::WatchdogEvent event) {
        const bool stalled = event == rt::WatchdogEvent::stalled;
        if (task == "tick") parts_->publisher->set_tick_stalled(stalled);
        log(stalled ? LogLevel::error : LogLevel::warning,
            std::string("watchdog: the ") + std::string(task) + (stalled ? " thread has stalled" : " thread is back"));
      },
      [this] {
        Parts& p = *parts_;
        if (p.keep_alive_interval_ns == 0) return;
        const std::int64_t now = rt::monotonic_now_ns();
        if (now - p.last_keep_alive_ns < p.keep_alive_interval_ns) return;
        sd_notify(0, "WATCHDOG=1");
        p.last_keep_alive_ns = now;
      });
  // Lockstep runs as fast as it can: no tick deadline to watch.
  const std::int64_t tick_timeout = parts.options.lockstep ? 3'600'000'000'000 : parts.config.watchdog.stall_after_ns;
  parts.tick_heartbeat = &parts.watchdog->register_task("tick", tick_timeout);
  parts.publisher_heartbeat = &parts.watchdog->register_task("publisher", kPublisherStallNs);

  if (!parts.options.lockstep) {
    for (auto& camera : parts.cameras) parts.camera_threads.push_back(std::make_unique<hal::CameraThread>(*camera));
    if (parts.can_receiver) {
      parts.can_thread = std::thread([&parts] { parts.can_receiver->run(); });
    } else {
      parts.can_thread = std::thread([&parts] { parts.can_replay->run(parts.can_replay_stop); });
    }
  }
  if (parts.recorder && !parts.options.lockstep) {
    parts.recorder_thread = std::thread([&parts] { parts.recorder->run(parts.recorder_stop); });
  }
  parts.publisher_thread = std::thread([this] {
    parts_->publisher->run(parts_->publisher_stop, parts_->publisher_heartbeat, [this] {
      if (reopen_log_requested_.exchange(false, std::memory_order_relaxed)) reopen_log();
    });
  });
}

void Daemon::start_watchdog() {
  // Only now: start-up (memory locking, pre-faulting) takes longer than a tick may.
  parts_->tick_heartbeat->beat();
  parts_->watchdog->start();
}

void Daemon::tick(const rt::Tick& tick, std::int64_t sensor_now_ns) noexcept {
  Parts& parts = *parts_;
  parts.tick_heartbeat->beat();
  if (parts.options.inject_tick_stall_at != 0 && tick.index == parts.options.inject_tick_stall_at) {
    rt::sleep_until_ns(rt::monotonic_now_ns() + parts.config.watchdog.stall_after_ns * 2);  // fault injection
  }
  const std::int64_t lockstep_budget = parts.options.lockstep_rollout_budget_ns;
  const std::int64_t deadline =
      parts.options.lockstep ? (lockstep_budget > 0 ? tick.start_ns + lockstep_budget : 0) : tick.budget_end_ns;
  const std::int64_t inputs_taken_ns = rt::realtime_now_ns();
  TickReport report = parts.monitor_tick->run(tick.index + 1, sensor_now_ns, deadline);
  report.stamp_ns = inputs_taken_ns;
  report.latency_us =
      static_cast<std::uint32_t>(std::max<std::int64_t>(0, rt::monotonic_now_ns() - tick.start_ns) / 1000);
  const std::uint64_t misses = parts.task->counters().deadline_misses;
  report.deadline_misses = misses;
  report.deadline_missed = misses != parts.last_deadline_misses;
  parts.last_deadline_misses = misses;
  parts.last_tick = tick.index + 1;
  if (report.rollout_cut_short) parts.rollouts_cut_short.fetch_add(1, std::memory_order_relaxed);
  if (parts.recorder) {
    RecorderTick kept;
    kept.report = report;
    kept.sensor_ns = sensor_now_ns;
    kept.frame_sequence = parts.monitor_tick->last_inputs().camera_sequence;
    parts.recorder->on_tick(kept);
  }
  if (!parts.publisher->ring().try_push(report)) {
    parts.publisher->counters().ring_full.fetch_add(1, std::memory_order_relaxed);
  }
  parts.tick_heartbeat->beat();
}

std::int64_t Daemon::lockstep_time_ns(std::uint64_t frame) const noexcept {
  const double fps = parts_->config.cameras.empty() ? 10.0 : parts_->config.cameras.front().frames_per_second;
  return parts_->lockstep_start_ns + static_cast<std::int64_t>(std::llround(static_cast<double>(frame) * 1e9 / fps));
}

bool Daemon::step_sources(std::uint64_t frame) {
  Parts& parts = *parts_;
  const std::int64_t time = lockstep_time_ns(frame);
  // A camera whose recording ends first is a camera that stopped delivering:
  // its last frame ages into a stale fault while the others go on, as it
  // would on the vehicle. The clip ends when no camera has a frame left.
  bool any_frame = false;
  for (hal::ImageDirectorySource* camera : parts.lockstep_cameras) any_frame = camera->next(time) || any_frame;
  if (!any_frame) return false;
  parts.can_replay->advance_to(time);
  return true;
}

std::uint64_t Daemon::run_lockstep() {
  start();
  start_watchdog();
  std::uint64_t frame = 0;
  for (; !stop_requested_.load(std::memory_order_relaxed) && step_sources(frame); ++frame) {
    // Lockstep hands over every report: wait for room rather than drop one.
    while (parts_->publisher->ring().size_approx() >= ReportPublisher::Ring::capacity()) {
      rt::sleep_until_ns(rt::monotonic_now_ns() + 200'000);
    }
    const std::vector<std::uint64_t>& requests = parts_->options.record_requests_at;
    if (std::find(requests.begin(), requests.end(), frame + 1) != requests.end()) request_recording();
    rt::Tick lockstep_tick;
    lockstep_tick.index = frame;
    lockstep_tick.start_ns = rt::monotonic_now_ns();
    lockstep_tick.release_ns = lockstep_tick.start_ns;
    tick(lockstep_tick, lockstep_time_ns(frame));
    // Lockstep records every window: the recorder works between the ticks.
    if (parts_->recorder) parts_->recorder->poll();
  }
  stop();
  return frame;
}

int Daemon::run() {
  Parts& parts = *parts_;
  start();
  rt::setup::ProcessSetupConfig process;
  process.lock_memory = parts.config.realtime.lock_memory;
  process.heap_reserve_bytes = parts.config.realtime.heap_reserve_bytes;
  std::vector<rt::setup::SetupStep> steps = rt::setup::prepare_process(process);
  // Before the tick thread takes SCHED_FIFO and its CPU: threads inherit both,
  // and a watchdog on the tick's CPU below its priority could not see it stall.
  start_watchdog();
  rt::setup::ThreadSetupConfig thread;
  thread.fifo_priority = parts.config.realtime.tick_priority;
  if (parts.config.realtime.tick_cpu >= 0) thread.cpus = {parts.config.realtime.tick_cpu};
  for (rt::setup::SetupStep& step : rt::setup::configure_current_thread(thread)) steps.push_back(std::move(step));
  bool all_ok = true;
  for (const rt::setup::SetupStep& step : steps) {
    if (step.ok) continue;
    all_ok = false;
    log(parts.config.realtime.require ? LogLevel::error : LogLevel::warning, step.name + ": " + step.detail);
  }
  if (!all_ok && parts.config.realtime.require) {
    log(LogLevel::error, "realtime.require = true in " + parts.config.file + ": stopping");
    stop();
    return 3;
  }
  sd_notify(0, "READY=1\nSTATUS=monitoring");
  log(LogLevel::info, "ready: " + std::to_string(parts.config.tick.period_ns / 1'000'000) + " ms period, " +
                          std::to_string(parts.config.tick.budget_ns / 1'000'000) + " ms budget");
  if (!stop_requested_.load(std::memory_order_relaxed)) {
    parts.task->run([this](const rt::Tick& tick) noexcept { this->tick(tick, tick.start_ns); });
  }
  sd_notify(0, "STOPPING=1");
  stop();
  const rt::PeriodicTaskCounters counters = parts.task->counters();
  const rt::LatencySummary compute = parts.task->compute_time().summary();
  const rt::LatencySummary jitter = parts.task->start_jitter().summary();
  char summary[256];
  std::snprintf(summary, sizeof(summary),
                "stopped after %llu ticks: %llu deadline misses, %llu overruns; tick compute median %.3f ms, p99 "
                "%.3f ms, max %.3f ms; start jitter p99 %.3f ms, max %.3f ms",
                static_cast<unsigned long long>(counters.ticks),
                static_cast<unsigned long long>(counters.deadline_misses),
                static_cast<unsigned long long>(counters.overruns), static_cast<double>(compute.median_ns) / 1e6,
                static_cast<double>(compute.p99_ns) / 1e6, static_cast<double>(compute.max_ns) / 1e6,
                static_cast<double>(jitter.p99_ns) / 1e6, static_cast<double>(jitter.max_ns) / 1e6);
  log(LogLevel::info, summary);
  const PublisherCounters& published = parts.publisher->counters();
  const std::uint64_t dds_failures = published.dds_failures.load(), can_failures = published.can_failures.load(),
                      ring_full = published.ring_full.load(), stall_reports = published.stall_reports.load();
  if (dds_failures + can_failures + ring_full + stall_reports > 0) {
    log(LogLevel::warning, "publishing: " + std::to_string(dds_failures) + " DDS writes and " +
                               std::to_string(can_failures) + " CAN frames failed, " + std::to_string(ring_full) +
                               " reports dropped (ring full), " + std::to_string(stall_reports) +
                               " FAULT reports for a stalled tick");
  }
  return 0;
}

void Daemon::stop() {
  Parts& parts = *parts_;
  if (!parts.started) return;
  parts.started = false;
  if (parts.watchdog) parts.watchdog->stop();
  // The publisher first, then the last word at once, before the HAL threads
  // (a camera blocked in its driver must not delay it past systemd's stop timeout).
  parts.publisher_stop.store(true, std::memory_order_relaxed);
  if (parts.publisher_thread.joinable()) parts.publisher_thread.join();
  TickReport stopping;
  stopping.stamp_ns = rt::realtime_now_ns();
  stopping.tick = parts.last_tick + 1;
  stopping.faults = kFaultNotRunning;
  stopping.margin = stopping.value = std::numeric_limits<float>::quiet_NaN();
  parts.publisher->publish(stopping);
  for (auto& thread : parts.camera_threads) thread->stop();
  parts.camera_threads.clear();
  if (parts.can_receiver) parts.can_receiver->request_stop();
  parts.can_replay_stop.store(true, std::memory_order_relaxed);
  if (parts.can_thread.joinable()) parts.can_thread.join();
  // Last: the recording under way is written with what the histories hold.
  if (parts.recorder_thread.joinable()) {
    parts.recorder_stop.store(true, std::memory_order_relaxed);
    parts.recorder_thread.join();
  } else if (parts.recorder) {
    parts.recorder->finish();
  }
}

const rt::PeriodicTask& Daemon::task() const noexcept { return *parts_->task; }
std::uint64_t Daemon::reports_published() const noexcept {
  return parts_->publisher->counters().reports.load(std::memory_order_relaxed);
}
std::uint64_t Daemon::reports_dropped() const noexcept {
  return parts_->publisher->counters().ring_full.load(std::memory_order_relaxed);
}
std::uint64_t Daemon::recordings_written() const noexcept {
  return parts_->recorder ? parts_->recorder->counters().written.load(std::memory_order_relaxed) : 0;
}
std::uint64_t Daemon::recordings_dropped() const noexcept {
  return parts_->recorder ? parts_->recorder->counters().dropped.load(std::memory_order_relaxed) : 0;
}

}  // namespace lsre::daemon
