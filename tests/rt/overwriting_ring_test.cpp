// OverwritingRing: a full ring keeps the newest N and counts the rest as lost;
// under two threads every pushed element is either read once, in order and
// intact, or counted lost, exactly.
#include "lsre/rt/overwriting_ring.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "stress.hpp"

namespace lsre::rt {
namespace {

TEST(OverwritingRing, KeepsTheNewestAndCountsTheOverwritten) {
  OverwritingRing<int, 4> ring;
  for (int i = 0; i < 7; ++i) ring.push(i);
  int out = -1;
  for (int expected = 3; expected < 7; ++expected) {
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out, expected);
  }
  EXPECT_FALSE(ring.try_pop(out));
  EXPECT_EQ(ring.lost(), 3U);
  EXPECT_EQ(ring.pushed(), 7U);
}

TEST(OverwritingRing, LosesNothingWhenTheReaderKeepsUp) {
  OverwritingRing<int, 4> ring;
  int out = -1;
  for (int i = 0; i < 100; ++i) {
    ring.push(i);
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out, i);
  }
  EXPECT_EQ(ring.lost(), 0U);
}

TEST(OverwritingRing, TwoThreadsAccountForEveryElement) {
  auto ring = std::make_unique<OverwritingRing<test::CheckedValue, 16>>();
  std::atomic<bool> producer_done{false};
  std::uint64_t pushed = 0;

  std::thread producer([&] {
    const auto stop_at = std::chrono::steady_clock::now() + test::stress_duration();
    while (std::chrono::steady_clock::now() < stop_at) {
      for (int i = 0; i < 64; ++i) ring->push(test::make_checked(pushed++));
    }
    producer_done.store(true, std::memory_order_release);
  });

  std::uint64_t popped = 0;
  std::uint64_t not_increasing = 0;
  std::uint64_t torn = 0;
  std::uint64_t previous = 0;
  bool first = true;
  for (;;) {
    const bool done = producer_done.load(std::memory_order_acquire);
    test::CheckedValue value;
    bool got_any = false;
    while (ring->try_pop(value)) {
      got_any = true;
      if (!test::is_consistent(value)) ++torn;
      if (!first && value.sequence <= previous) ++not_increasing;
      previous = value.sequence;
      first = false;
      ++popped;
    }
    if (done && !got_any) break;
  }
  producer.join();

  EXPECT_GT(pushed, 1000U);
  EXPECT_GT(popped, 0U);
  EXPECT_EQ(torn, 0U) << "a value overwritten mid-copy was returned";
  EXPECT_EQ(not_increasing, 0U) << "an element was read twice or out of order";
  EXPECT_EQ(popped + ring->lost(), pushed) << "elements vanished without being counted lost";
  EXPECT_EQ(previous, pushed - 1) << "the newest element must be readable at the end";
}

}  // namespace
}  // namespace lsre::rt
