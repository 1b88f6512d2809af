// PeriodicTask's bookkeeping (see periodic_task.hpp).
#include "lsre/rt/periodic_task.hpp"

#include <stdexcept>
#include <string>

namespace lsre::rt {

PeriodicTask::PeriodicTask(const PeriodicTaskConfig& config) : config_(config) {
  if (config.period_ns <= 0) {
    throw std::invalid_argument("PeriodicTask: period must be positive, got " + std::to_string(config.period_ns) +
                                " ns");
  }
  if (config.budget_ns <= 0 || config.budget_ns > config.period_ns) {
    throw std::invalid_argument("PeriodicTask: budget must be in (0, period] = (0, " +
                                std::to_string(config.period_ns) + "] ns, got " + std::to_string(config.budget_ns) +
                                " ns");
  }
}

Tick PeriodicTask::make_tick(std::uint64_t index, std::int64_t release_ns, std::int64_t start_ns) noexcept {
  start_jitter_.record(start_ns - release_ns);
  return Tick{index, release_ns, start_ns, release_ns + config_.budget_ns, release_ns + config_.period_ns};
}

std::int64_t PeriodicTask::finish_tick(const Tick& tick, std::int64_t end_ns) noexcept {
  const std::int64_t compute_ns = end_ns - tick.start_ns;
  compute_time_.record(compute_ns);
  if (compute_ns > config_.budget_ns) overruns_.fetch_add(1, std::memory_order_relaxed);

  std::int64_t next_release = tick.deadline_ns;
  if (end_ns > next_release) {
    deadline_misses_.fetch_add(1, std::memory_order_relaxed);
    // Skip every release that is already wholly past; run the latest one now.
    const std::int64_t skipped = (end_ns - next_release) / config_.period_ns;
    skipped_releases_.fetch_add(static_cast<std::uint64_t>(skipped), std::memory_order_relaxed);
    next_release += skipped * config_.period_ns;
  }
  ticks_.fetch_add(1, std::memory_order_relaxed);
  return next_release;
}

PeriodicTaskCounters PeriodicTask::counters() const noexcept {
  return {ticks_.load(std::memory_order_relaxed), overruns_.load(std::memory_order_relaxed),
          deadline_misses_.load(std::memory_order_relaxed), skipped_releases_.load(std::memory_order_relaxed)};
}

}  // namespace lsre::rt
