// Seqlock: readers never see a torn or older value while a writer hammers it,
// and always see the last value once the writer stops.
#include "lsre/rt/seqlock.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "stress.hpp"

namespace lsre::rt {
namespace {

TEST(Seqlock, ReturnsWhatWasStoredAndCountsVersions) {
  Seqlock<test::CheckedValue> seqlock(test::make_checked(5));
  EXPECT_EQ(seqlock.load().sequence, 5U);
  EXPECT_EQ(seqlock.version(), 0U);
  seqlock.store(test::make_checked(6));
  seqlock.store(test::make_checked(7));
  EXPECT_EQ(seqlock.version(), 2U);
  const auto value = seqlock.try_load();
  ASSERT_TRUE(value.has_value()) << "no writer is active, so one attempt must succeed";
  EXPECT_EQ(value->sequence, 7U);
  EXPECT_TRUE(test::is_consistent(*value));
}

TEST(Seqlock, ReadersNeverSeeTornOrOlderValues) {
  Seqlock<test::CheckedValue> seqlock(test::make_checked(0));
  std::atomic<bool> writer_done{false};
  std::uint64_t last_written = 0;

  std::thread writer([&] {
    const auto stop_at = std::chrono::steady_clock::now() + test::stress_duration();
    while (std::chrono::steady_clock::now() < stop_at) {
      for (int i = 0; i < 64; ++i) seqlock.store(test::make_checked(++last_written));
    }
    writer_done.store(true, std::memory_order_release);
  });

  std::uint64_t reads = 0;
  std::uint64_t torn = 0;
  std::uint64_t went_back = 0;
  std::uint64_t previous = 0;
  std::uint64_t bounded_reads_given_up = 0;
  while (!writer_done.load(std::memory_order_acquire)) {
    // Every other read uses the bounded form a real-time reader uses.
    test::CheckedValue value;
    if (reads % 2 == 0) {
      value = seqlock.load();
    } else if (auto attempt = seqlock.try_load(4)) {
      value = *attempt;
    } else {
      ++bounded_reads_given_up;
      ++reads;
      continue;
    }
    if (!test::is_consistent(value)) ++torn;
    if (value.sequence < previous) ++went_back;
    previous = value.sequence;
    ++reads;
  }
  writer.join();
  const test::CheckedValue final_value = seqlock.load();

  EXPECT_GT(reads, 100U);
  RecordProperty("bounded_reads_given_up", static_cast<int>(bounded_reads_given_up));
  EXPECT_EQ(torn, 0U);
  EXPECT_EQ(went_back, 0U);
  EXPECT_EQ(final_value.sequence, last_written);
  EXPECT_EQ(seqlock.version(), last_written);
}

}  // namespace
}  // namespace lsre::rt
