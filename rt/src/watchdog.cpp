// Watchdog (see watchdog.hpp).
#include "lsre/rt/watchdog.hpp"

#include <stdexcept>
#include <utility>

namespace lsre::rt {
namespace {
// The watchdog whose supervisor runs on this thread, if any: lets stop() know
// it was called from a callback without touching thread_, which start() may
// still be assigning when the supervisor first runs.
thread_local const Watchdog* supervising_here = nullptr;
}  // namespace

Watchdog::Watchdog(const WatchdogConfig& config, FaultCallback on_fault, KeepAliveHook keep_alive)
    : config_(config), on_fault_(std::move(on_fault)), keep_alive_(std::move(keep_alive)) {
  if (config.check_period_ns <= 0) throw std::invalid_argument("Watchdog: check period must be positive");
}

Watchdog::~Watchdog() { stop(); }

Heartbeat& Watchdog::register_task(std::string_view name, std::int64_t timeout_ns) {
  if (thread_.joinable()) throw std::logic_error("Watchdog: register '" + std::string(name) + "' before start()");
  if (task_count_ == kMaxTasks) {
    throw std::logic_error("Watchdog: cannot register '" + std::string(name) + "': all " + std::to_string(kMaxTasks) +
                           " task slots are taken");
  }
  if (timeout_ns <= 0)
    throw std::invalid_argument("Watchdog: task '" + std::string(name) + "' needs a positive timeout");
  SupervisedTask& task = tasks_[task_count_++];
  task.name = name;
  task.timeout_ns = timeout_ns;
  task.heartbeat.beat();
  return task.heartbeat;
}

void Watchdog::start() {
  if (thread_.joinable()) return;
  for (std::size_t i = 0; i < task_count_; ++i) tasks_[i].heartbeat.beat();
  stop_requested_.store(false, std::memory_order_relaxed);
  thread_ = std::thread([this] { supervise(); });
}

void Watchdog::stop() noexcept {
  stop_requested_.store(true, std::memory_order_relaxed);
  // From a callback (the watchdog thread itself) joining would deadlock: the
  // flag alone ends the loop once the callback returns; the destructor joins.
  if (supervising_here == this) return;
  if (thread_.joinable()) thread_.join();
}

void Watchdog::check(std::int64_t now_ns) {
  bool any_stalled = false;
  for (std::size_t i = 0; i < task_count_; ++i) {
    SupervisedTask& task = tasks_[i];
    const bool stalled = now_ns - task.heartbeat.last_beat_ns() > task.timeout_ns;
    if (stalled != task.stalled) {
      task.stalled = stalled;
      if (on_fault_) on_fault_(task.name, stalled ? WatchdogEvent::stalled : WatchdogEvent::recovered);
    }
    any_stalled = any_stalled || stalled;
  }
  any_stalled_.store(any_stalled, std::memory_order_relaxed);
  if (!any_stalled && keep_alive_) keep_alive_();
}

// A callback that throws here ends the process (noexcept): a broken watchdog
// must not keep feeding systemd's keep-alive.
void Watchdog::supervise() noexcept {
  supervising_here = this;
  std::int64_t next_check = monotonic_now_ns() + config_.check_period_ns;
  while (!stop_requested_.load(std::memory_order_relaxed)) {
    sleep_until_ns(next_check);
    const std::int64_t now = monotonic_now_ns();
    check(now);
    next_check += config_.check_period_ns;
    if (next_check < now) next_check = now + config_.check_period_ns;  // fell behind: no burst of checks
  }
}

}  // namespace lsre::rt
