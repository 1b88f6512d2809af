// Replay of a candump log into a frame handler: lockstep by log time, and
// paced at the logged intervals (scaled by the speed), stopped on request.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "lsre/hal/candump_replay.hpp"
#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::hal {
namespace {

constexpr std::int64_t kMillisecond = 1'000'000;
constexpr std::int64_t kStart = 1'700'000'000'000'000'000LL;

class CandumpReplayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() /
             ("lsre_replay_" + std::to_string(getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".log"))
                .string();
    std::ofstream log(path_);
    log << "(1700000000.000000) can0 100#01\n"
           "(1700000000.010000) can0 101#02\n"
           "not a frame\n"
           "(1700000000.010000) can0 102#03\n"
           "(1700000000.040000) can0 100#04\n";
  }
  void TearDown() override { std::filesystem::remove(path_); }

  std::string path_;
};

TEST_F(CandumpReplayTest, LockstepHandsOverEveryFrameUpToTheGivenLogTime) {
  std::vector<CanFrame> frames;
  CandumpReplay replay(path_, [&](const CanFrame& frame) { frames.push_back(frame); });
  EXPECT_EQ(replay.first_log_time_ns(), kStart);
  EXPECT_EQ(replay.advance_to(kStart - 1), 0U);
  EXPECT_EQ(replay.advance_to(kStart), 1U);
  EXPECT_EQ(replay.advance_to(kStart + 10 * kMillisecond), 2U) << "both frames logged at +10 ms";
  EXPECT_EQ(replay.advance_to(kStart + 39 * kMillisecond), 0U);
  EXPECT_FALSE(replay.finished());
  EXPECT_EQ(replay.advance_to(kStart + 1000 * kMillisecond), 1U);
  EXPECT_TRUE(replay.finished());
  ASSERT_EQ(frames.size(), 4U);
  for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(frames[i].data[0], i + 1);
  EXPECT_EQ(frames[3].timestamp_ns, kStart + 40 * kMillisecond) << "lockstep keeps the logged stamps";
  ASSERT_EQ(replay.skipped().size(), 1U);
  EXPECT_EQ(replay.skipped()[0].line_number, 3U);
}

TEST_F(CandumpReplayTest, PacedReplayKeepsTheLoggedIntervalsScaledBySpeed) {
  std::vector<CanFrame> frames;
  std::vector<std::int64_t> seen_at;
  CandumpReplay replay(path_, [&](const CanFrame& frame) {
    frames.push_back(frame);
    seen_at.push_back(rt::monotonic_now_ns());
  });
  const std::atomic<bool> stop{false};
  ASSERT_TRUE(replay.run(stop, 2.0));
  ASSERT_EQ(frames.size(), 4U);
  const std::int64_t expected[] = {0, 5 * kMillisecond, 5 * kMillisecond, 20 * kMillisecond};
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].timestamp_ns - frames[0].timestamp_ns, expected[i]) << "restamped at its due time";
    EXPECT_GE(seen_at[i], frames[i].timestamp_ns) << "handed over early";
  }
  EXPECT_TRUE(replay.finished());
}

TEST_F(CandumpReplayTest, PacedReplayStopsWhenAsked) {
  {
    std::ofstream log(path_, std::ios::app);
    log << "(1700000100.000000) can0 100#05\n";  // 100 s later
  }
  std::size_t handed = 0;
  CandumpReplay replay(path_, [&](const CanFrame&) { ++handed; });
  std::atomic<bool> stop{false};
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    stop.store(true);
  });
  EXPECT_FALSE(replay.run(stop));
  stopper.join();
  EXPECT_EQ(handed, 4U);
  EXPECT_FALSE(replay.finished());
  EXPECT_THROW(replay.run(stop, 0.0), std::invalid_argument);
}

TEST_F(CandumpReplayTest, AMissingLogIsAClearError) {
  try {
    CandumpReplay replay("/nonexistent/can.log", [](const CanFrame&) {});
    FAIL();
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/can.log"), std::string::npos);
  }
}

}  // namespace
}  // namespace lsre::hal
