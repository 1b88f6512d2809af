// Watchdog: a supervisor thread that checks the heartbeats of registered tasks.
//
// A task beats its Heartbeat (one relaxed atomic store of the clock: cheap
// enough for the 100 ms path). Every check period the watchdog compares each
// heartbeat's age with that task's timeout. When a task stalls, the fault
// callback is called once; when it beats again, once more with `recovered`.
// While every task is healthy, each check calls the keep-alive hook (the
// daemon wires sd_notify("WATCHDOG=1") to it), and while any task is stalled
// the hook is not called, so systemd restarts a process whose tick has hung.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <thread>

#include "lsre/rt/cache_line.hpp"
#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::rt {

/// One task's proof of life, written by the task, read by the watchdog.
class Heartbeat {
 public:
  /// Records that the task is alive now. Wait-free, no system call.
  void beat() noexcept { last_beat_ns_.store(monotonic_now_ns(), std::memory_order_relaxed); }
  [[nodiscard]] std::int64_t last_beat_ns() const noexcept { return last_beat_ns_.load(std::memory_order_relaxed); }

 private:
  alignas(kCacheLineSize) std::atomic<std::int64_t> last_beat_ns_{0};
};

enum class WatchdogEvent { stalled, recovered };

struct WatchdogConfig {
  std::int64_t check_period_ns = 10 * kNanosecondsPerMillisecond;
};

class Watchdog {
 public:
  using FaultCallback = std::function<void(std::string_view task_name, WatchdogEvent event)>;
  using KeepAliveHook = std::function<void()>;
  static constexpr std::size_t kMaxTasks = 16;

  /// `on_fault` and `keep_alive` run on the watchdog thread; either may be empty.
  Watchdog(const WatchdogConfig& config, FaultCallback on_fault, KeepAliveHook keep_alive);
  ~Watchdog();
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

  /// Registers a task that must beat at least every `timeout_ns`. Only before
  /// start(); throws std::logic_error when started or full, std::invalid_argument
  /// on a non-positive timeout. The reference stays valid for the watchdog's life.
  Heartbeat& register_task(std::string_view name, std::int64_t timeout_ns);

  /// Starts the supervisor thread; every task's timeout counts from now.
  void start();
  /// Stops and joins the supervisor thread (also done by the destructor).
  /// Called from a callback, it only asks the thread to end.
  void stop() noexcept;

  /// One supervision pass at time `now_ns`: what the thread does every check
  /// period. Public so a test can drive the watchdog by hand, without
  /// start(); never call it while the thread runs.
  void check(std::int64_t now_ns);

  /// Whether any task was stalled at the last check. Any thread.
  [[nodiscard]] bool any_stalled() const noexcept { return any_stalled_.load(std::memory_order_relaxed); }

 private:
  struct SupervisedTask {
    std::string name;
    std::int64_t timeout_ns = 0;
    bool stalled = false;
    Heartbeat heartbeat;
  };

  void supervise() noexcept;

  WatchdogConfig config_;
  FaultCallback on_fault_;
  KeepAliveHook keep_alive_;
  std::array<SupervisedTask, kMaxTasks> tasks_;
  std::size_t task_count_ = 0;
  std::atomic<bool> any_stalled_{false};
  std::atomic<bool> stop_requested_{false};
  std::thread thread_;
};

}  // namespace lsre::rt
