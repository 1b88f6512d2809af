// PeriodicTask: overruns and deadline misses are counted exactly for the
// ticks that cause them, releases stay on the absolute grid, and a bad
// configuration is refused.
#include "lsre/rt/periodic_task.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace lsre::rt {
namespace {

constexpr std::int64_t kMillisecond = kNanosecondsPerMillisecond;

/// Busy-waits (rather than sleeps) so the body's duration does not depend on
/// the scheduler waking it up on time.
void spin_for(std::int64_t duration_ns) noexcept {
  const std::int64_t until = monotonic_now_ns() + duration_ns;
  while (monotonic_now_ns() < until) {
  }
}

/// Runs `scenario` (which returns "" when every count came out as expected, or
/// what did not) up to three times, and returns the last answer. A real task
/// on a loaded two-core machine (ctest runs training and the TSAN suite beside
/// it) is now and then preempted past its budget for a tick that does nothing;
/// a miscount shows on every attempt, a preemption on one.
template <typename Scenario>
std::string first_exact_run(Scenario scenario) {
  std::string mismatch;
  for (int attempt = 0; attempt < 3; ++attempt) {
    mismatch = scenario();
    if (mismatch.empty()) break;
  }
  return mismatch;
}

std::string differs(const char* what, std::uint64_t got, std::uint64_t expected) {
  return got == expected
             ? ""
             : std::string(what) + " " + std::to_string(got) + ", expected " + std::to_string(expected) + "; ";
}

TEST(PeriodicTask, CountsExactlyTheTicksThatExceedTheirBudget) {
  const std::string mismatch = first_exact_run([] {
    PeriodicTask task({.period_ns = 100 * kMillisecond, .budget_ns = 20 * kMillisecond});
    const std::set<std::uint64_t> slow_ticks = {3, 7, 11};
    task.run([&](const Tick& tick) noexcept {
      if (slow_ticks.count(tick.index) != 0) spin_for(45 * kMillisecond);
      if (tick.index == 14) task.request_stop();
    });
    const PeriodicTaskCounters counters = task.counters();
    std::string wrong = differs("ticks", counters.ticks, 15) +
                        differs("overruns", counters.overruns, slow_ticks.size()) +
                        differs("deadline misses (45 ms fits in the 100 ms period)", counters.deadline_misses, 0) +
                        differs("compute times", task.compute_time().count(), 15);
    if (task.compute_time().max_ns() < 45 * kMillisecond) wrong += "the longest compute time is under 45 ms; ";
    return wrong;
  });
  EXPECT_EQ(mismatch, "");
}

TEST(PeriodicTask, ATickPastTheNextReleaseIsADeadlineMissAndSkipsReleases) {
  const std::string mismatch = first_exact_run([] {
    PeriodicTask task({.period_ns = 50 * kMillisecond, .budget_ns = 20 * kMillisecond});
    std::vector<Tick> ticks;
    ticks.reserve(8);
    task.run([&](const Tick& tick) noexcept {
      ticks.push_back(tick);
      if (tick.index == 2) spin_for(120 * kMillisecond);  // ends between releases +2 and +3
      if (tick.index == 5) task.request_stop();
    });
    const PeriodicTaskCounters counters = task.counters();
    std::string wrong =
        differs("deadline misses", counters.deadline_misses, 1) + differs("overruns", counters.overruns, 1) +
        differs("skipped releases (release +1 after the slow tick passed wholly)", counters.skipped_releases, 1) +
        differs("ticks", ticks.size(), 6);
    if (!wrong.empty()) return wrong;
    wrong += differs("release gap across the slow tick (the grid is kept)",
                     static_cast<std::uint64_t>(ticks[3].release_ns - ticks[2].release_ns), 2 * 50 * kMillisecond);
    if (ticks[3].start_ns < ticks[2].start_ns + 120 * kMillisecond) wrong += "the late tick did not run at once; ";
    wrong += differs("release gap after it", static_cast<std::uint64_t>(ticks[4].release_ns - ticks[3].release_ns),
                     50 * kMillisecond);
    return wrong;
  });
  EXPECT_EQ(mismatch, "");
}

TEST(PeriodicTask, ReleasesStayOnTheAbsoluteGridOverAHundredTicks) {
  constexpr std::int64_t kPeriod = 10 * kMillisecond;
  PeriodicTask task({.period_ns = kPeriod, .budget_ns = kPeriod});
  std::vector<Tick> ticks;
  ticks.reserve(101);
  task.run([&](const Tick& tick) noexcept {
    ticks.push_back(tick);
    spin_for(kMillisecond);  // a body that takes time must not push the schedule
    if (tick.index == 100) task.request_stop();
  });
  ASSERT_EQ(ticks.size(), 101U);
  // Every release lies on the grid of the first, whatever the machine's load:
  // a tick held up past a whole period skips releases (counted) rather than
  // shifting the grid. On an idle machine no release is skipped.
  std::int64_t skipped = 0;
  for (std::size_t i = 1; i < ticks.size(); ++i) {
    const std::int64_t gap = ticks[i].release_ns - ticks[i - 1].release_ns;
    EXPECT_EQ(gap % kPeriod, 0) << "tick " << i;
    EXPECT_GE(gap, kPeriod) << "tick " << i;
    skipped += gap / kPeriod - 1;
    EXPECT_GE(ticks[i].start_ns, ticks[i].release_ns);
  }
  EXPECT_EQ(static_cast<std::uint64_t>(skipped), task.counters().skipped_releases);
  EXPECT_EQ(ticks[100].release_ns - ticks[0].release_ns, (100 + skipped) * kPeriod) << "no drift over 100 ticks";
  EXPECT_EQ(task.start_jitter().count(), 101U);
}

TEST(PeriodicTask, TickCarriesItsBudgetEndAndDeadline) {
  PeriodicTask task({.period_ns = 20 * kMillisecond, .budget_ns = 5 * kMillisecond});
  Tick seen;
  task.run([&](const Tick& tick) noexcept {
    seen = tick;
    task.request_stop();
  });
  EXPECT_EQ(seen.budget_end_ns - seen.release_ns, 5 * kMillisecond);
  EXPECT_EQ(seen.deadline_ns - seen.release_ns, 20 * kMillisecond);
}

TEST(PeriodicTask, AStopDuringTheSleepRunsNoFurtherTick) {
  PeriodicTask task({.period_ns = 200 * kMillisecond, .budget_ns = 200 * kMillisecond});
  std::atomic<int> bodies{0};
  std::thread stopper;
  task.run([&](const Tick& tick) noexcept {
    bodies.fetch_add(1);
    if (tick.index == 0) {
      stopper = std::thread([&task] {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));  // while run() sleeps
        task.request_stop();
      });
    }
  });
  stopper.join();
  EXPECT_EQ(bodies.load(), 1);
  EXPECT_EQ(task.counters().ticks, 1U);

  // The task can run again after it returned.
  task.run([&](const Tick&) noexcept { task.request_stop(); });
  EXPECT_EQ(task.counters().ticks, 2U);
}

TEST(PeriodicTask, RefusesABadConfiguration) {
  EXPECT_THROW(PeriodicTask({.period_ns = 0, .budget_ns = 1}), std::invalid_argument);
  EXPECT_THROW(PeriodicTask({.period_ns = 10, .budget_ns = 11}), std::invalid_argument);
  EXPECT_THROW(PeriodicTask({.period_ns = 10, .budget_ns = 0}), std::invalid_argument);
}

}  // namespace
}  // namespace lsre::rt
