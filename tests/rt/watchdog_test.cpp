// Watchdog: stall and recovery are reported once each, keep-alive stops while
// a task is stalled; first driven by hand through check(), then for real with
// the supervisor thread and a task that stops beating.
#include "lsre/rt/watchdog.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace lsre::rt {
namespace {

constexpr std::int64_t kMillisecond = kNanosecondsPerMillisecond;

struct Recorder {
  std::mutex mutex;
  std::vector<std::string> events;
  std::atomic<int> keep_alives{0};

  Watchdog::FaultCallback fault_callback() {
    return [this](std::string_view task, WatchdogEvent event) {
      std::lock_guard lock(mutex);
      events.push_back(std::string(task) + (event == WatchdogEvent::stalled ? " stalled" : " recovered"));
    };
  }
  Watchdog::KeepAliveHook keep_alive_hook() {
    return [this] { keep_alives.fetch_add(1); };
  }
  std::vector<std::string> snapshot() {
    std::lock_guard lock(mutex);
    return events;
  }
};

TEST(Watchdog, ReportsStallOnceAndRecoveryOnceWhenDrivenByHand) {
  Recorder recorder;
  Watchdog watchdog({}, recorder.fault_callback(), recorder.keep_alive_hook());
  Heartbeat& tick = watchdog.register_task("tick", 100 * kMillisecond);
  Heartbeat& camera = watchdog.register_task("camera", 100 * kMillisecond);

  const std::int64_t now = monotonic_now_ns();
  watchdog.check(now);
  EXPECT_EQ(recorder.keep_alives.load(), 1);
  EXPECT_TRUE(recorder.snapshot().empty());

  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  camera.beat();
  const std::int64_t camera_beat = camera.last_beat_ns();
  watchdog.check(camera_beat + 60 * kMillisecond);  // tick >= 120 ms old, camera 60 ms
  EXPECT_EQ(recorder.snapshot(), std::vector<std::string>{"tick stalled"});
  watchdog.check(camera_beat + 70 * kMillisecond);
  EXPECT_EQ(recorder.snapshot().size(), 1U) << "a stall is reported once, not at every check";
  watchdog.check(camera_beat + 150 * kMillisecond);  // now the camera too
  EXPECT_TRUE(watchdog.any_stalled());
  EXPECT_EQ(recorder.keep_alives.load(), 1) << "no keep-alive while a task is stalled";

  tick.beat();
  camera.beat();
  watchdog.check(monotonic_now_ns());
  EXPECT_FALSE(watchdog.any_stalled());
  EXPECT_EQ(recorder.keep_alives.load(), 2);
  const std::vector<std::string> expected = {"tick stalled", "camera stalled", "tick recovered", "camera recovered"};
  EXPECT_EQ(recorder.snapshot(), expected);
}

TEST(Watchdog, SupervisorThreadCatchesATaskThatStopsBeating) {
  Recorder recorder;
  Watchdog watchdog({.check_period_ns = 5 * kMillisecond}, recorder.fault_callback(), recorder.keep_alive_hook());
  // The timeout is far above the 5 ms beat period so that a beater thread
  // descheduled on a loaded two-core machine (CI runs this under TSAN beside
  // other tests) is not taken for a stalled one.
  constexpr std::int64_t kTimeout = 250 * kMillisecond;
  Heartbeat& heartbeat = watchdog.register_task("tick", kTimeout);
  watchdog.start();

  auto beat_for = [&](std::chrono::milliseconds duration) {
    const auto until = std::chrono::steady_clock::now() + duration;
    while (std::chrono::steady_clock::now() < until) {
      heartbeat.beat();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  };
  auto wait_for_events = [&](std::size_t count, std::chrono::milliseconds limit) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (recorder.snapshot().size() < count && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  };

  beat_for(std::chrono::milliseconds(200));
  EXPECT_TRUE(recorder.snapshot().empty()) << "a beating task is healthy";
  EXPECT_GT(recorder.keep_alives.load(), 10);

  const std::int64_t stalled_at = heartbeat.last_beat_ns();
  wait_for_events(1, std::chrono::seconds(2));
  const std::int64_t detected_after = monotonic_now_ns() - stalled_at;
  ASSERT_EQ(recorder.snapshot(), std::vector<std::string>{"tick stalled"});
  // Detection needs the timeout plus at most one check period; allow
  // generous scheduling slack on a loaded two-core machine.
  EXPECT_LT(detected_after, kTimeout + 250 * kMillisecond);
  EXPECT_GE(detected_after, kTimeout);

  const int keep_alives_while_stalled = recorder.keep_alives.load();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(recorder.keep_alives.load(), keep_alives_while_stalled) << "keep-alive must stop while stalled";

  beat_for(std::chrono::milliseconds(50));
  wait_for_events(2, std::chrono::seconds(2));
  const std::vector<std::string> expected = {"tick stalled", "tick recovered"};
  EXPECT_EQ(recorder.snapshot(), expected);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_GT(recorder.keep_alives.load(), keep_alives_while_stalled) << "keep-alive resumes on recovery";
  watchdog.stop();
}

TEST(Watchdog, StopCalledFromItsOwnCallbackEndsTheThread) {
  Watchdog* self = nullptr;
  std::atomic<int> keep_alives{0};
  Watchdog watchdog({.check_period_ns = kMillisecond}, {}, [&] {
    if (keep_alives.fetch_add(1) == 2) self->stop();
  });
  self = &watchdog;
  watchdog.start();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (keep_alives.load() < 3 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(keep_alives.load(), 3) << "the supervisor must end after the callback that stopped it";
  watchdog.stop();  // joins; must not hang or terminate
}

TEST(Watchdog, RefusesLateOrInvalidRegistration) {
  Watchdog watchdog({}, {}, {});
  EXPECT_THROW(watchdog.register_task("zero", 0), std::invalid_argument);
  for (std::size_t i = 0; i < Watchdog::kMaxTasks; ++i)
    watchdog.register_task("task" + std::to_string(i), kMillisecond);
  EXPECT_THROW(watchdog.register_task("one too many", kMillisecond), std::logic_error);

  Watchdog started({}, {}, {});
  started.start();
  EXPECT_THROW(started.register_task("late", kMillisecond), std::logic_error);
}

}  // namespace
}  // namespace lsre::rt
