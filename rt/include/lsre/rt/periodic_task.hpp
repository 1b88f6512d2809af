// PeriodicTask: runs a body at an absolute-time period on the calling thread
// (the daemon's 100 ms tick), and measures how well it keeps time.
//
// Releases are on a fixed grid, start + n * period, slept to with
// clock_nanosleep(TIMER_ABSTIME), so the schedule does not drift however long
// each body takes. Per tick it records start jitter (wake-up minus release) and
// compute time (body duration) into LatencyHistograms, and counts
//   - overruns: ticks whose body took longer than the compute budget;
//   - deadline misses: ticks that ended after the next release. The releases
//     that passed meanwhile are skipped (counted, not run in a burst) and the
//     next tick starts at once, on the grid point it was late for.
// Counters and histograms are relaxed atomics written by the task's thread
// and readable from any other thread without locks.
#pragma once

#include <atomic>
#include <cstdint>
#include <utility>

#include "lsre/rt/latency_histogram.hpp"
#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::rt {

struct PeriodicTaskConfig {
  std::int64_t period_ns = 100 * kNanosecondsPerMillisecond;
  /// Compute time a tick may take before it counts as an overrun (<= period).
  std::int64_t budget_ns = 100 * kNanosecondsPerMillisecond;
};

/// What the body learns about the tick it runs in.
struct Tick {
  std::uint64_t index = 0;         ///< 0 for the first tick
  std::int64_t release_ns = 0;     ///< grid time this tick was released at
  std::int64_t start_ns = 0;       ///< when the body was called
  std::int64_t budget_end_ns = 0;  ///< release + budget: an anytime body stops by here
  std::int64_t deadline_ns = 0;    ///< release + period: the next release
};

/// Totals since run() began; each field read once, relaxed.
struct PeriodicTaskCounters {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;
  std::uint64_t deadline_misses = 0;
  std::uint64_t skipped_releases = 0;
};

class PeriodicTask {
 public:
  /// Fails (std::invalid_argument) on a non-positive period or a budget
  /// outside (0, period]: a configuration error, caught at start-up.
  explicit PeriodicTask(const PeriodicTaskConfig& config);
  PeriodicTask(const PeriodicTask&) = delete;
  PeriodicTask& operator=(const PeriodicTask&) = delete;

  /// Runs `body(const Tick&)` every period on this thread until
  /// request_stop(); the first release is one period from now. The body must
  /// not throw (it runs on the real-time path).
  template <typename Body>
  void run(Body&& body) noexcept {
    static_assert(noexcept(body(std::declval<const Tick&>())), "the tick body must be noexcept");
    std::int64_t release = monotonic_now_ns() + config_.period_ns;
    for (std::uint64_t index = 0;; ++index) {
      sleep_until_ns(release);
      // Checked after the sleep: a stop asked for while sleeping runs no tick.
      if (stop_requested_.load(std::memory_order_relaxed)) break;
      const Tick tick = make_tick(index, release, monotonic_now_ns());
      body(tick);
      release = finish_tick(tick, monotonic_now_ns());
    }
    stop_requested_.store(false, std::memory_order_relaxed);  // run() may be called again
  }

  /// Makes run() return after the tick in progress, or at its next wake-up
  /// without running a tick. Any thread; a stop asked for before run() makes
  /// it return at its first wake-up.
  void request_stop() noexcept { stop_requested_.store(true, std::memory_order_relaxed); }

  [[nodiscard]] PeriodicTaskCounters counters() const noexcept;
  [[nodiscard]] const LatencyHistogram& start_jitter() const noexcept { return start_jitter_; }
  [[nodiscard]] const LatencyHistogram& compute_time() const noexcept { return compute_time_; }
  [[nodiscard]] const PeriodicTaskConfig& config() const noexcept { return config_; }

 private:
  Tick make_tick(std::uint64_t index, std::int64_t release_ns, std::int64_t start_ns) noexcept;
  /// Records the tick's measurements and returns the next release.
  std::int64_t finish_tick(const Tick& tick, std::int64_t end_ns) noexcept;

  PeriodicTaskConfig config_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::uint64_t> deadline_misses_{0};
  std::atomic<std::uint64_t> skipped_releases_{0};
  LatencyHistogram start_jitter_;
  LatencyHistogram compute_time_;
};

}  // namespace lsre::rt
