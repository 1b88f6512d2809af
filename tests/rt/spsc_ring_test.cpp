// SpscRing: full/empty edges, FIFO order, move-only elements, and a two-thread
// stress run with random burst sizes checked for loss, duplication and order.
#include "lsre/rt/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <random>
#include <thread>

#include "stress.hpp"

namespace lsre::rt {
namespace {

TEST(SpscRing, HoldsExactlyCapacityElementsInOrder) {
  SpscRing<int, 4> ring;
  int out = 0;
  EXPECT_FALSE(ring.try_pop(out));
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.try_push(i));
  EXPECT_FALSE(ring.try_push(99)) << "a full ring must refuse, not overwrite";
  EXPECT_EQ(ring.size_approx(), 4U);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out, i);
  }
  EXPECT_FALSE(ring.try_pop(out));
}

TEST(SpscRing, WrapsAroundManyTimes) {
  SpscRing<std::uint64_t, 8> ring;
  std::uint64_t next_pushed = 0;
  std::uint64_t next_popped = 0;
  for (int round = 0; round < 1000; ++round) {
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(ring.try_push(next_pushed++));
    std::uint64_t out = 0;
    for (int i = 0; i < 5; ++i) {
      ASSERT_TRUE(ring.try_pop(out));
      ASSERT_EQ(out, next_popped++);
    }
  }
}

TEST(SpscRing, MovesMoveOnlyElements) {
  SpscRing<std::unique_ptr<int>, 2> ring;
  EXPECT_TRUE(ring.try_push(std::make_unique<int>(7)));
  std::unique_ptr<int> out;
  ASSERT_TRUE(ring.try_pop(out));
  ASSERT_NE(out, nullptr);
  EXPECT_EQ(*out, 7);
}

TEST(SpscRing, AFailedPushLeavesTheValueWithTheCaller) {
  SpscRing<std::unique_ptr<int>, 2> ring;
  ASSERT_TRUE(ring.try_push(std::make_unique<int>(1)));
  ASSERT_TRUE(ring.try_push(std::make_unique<int>(2)));
  auto third = std::make_unique<int>(3);
  EXPECT_FALSE(ring.try_push(std::move(third)));
  ASSERT_NE(third, nullptr) << "a refused push must not consume the value";
  EXPECT_EQ(*third, 3);
}

TEST(SpscRing, TwoThreadsLoseDuplicateAndReorderNothing) {
  auto ring = std::make_unique<SpscRing<test::CheckedValue, 64>>();
  std::atomic<bool> producer_done{false};
  std::uint64_t pushed = 0;
  std::uint64_t pushed_sum = 0;

  std::thread producer([&] {
    std::mt19937 random(1);
    const auto stop_at = std::chrono::steady_clock::now() + test::stress_duration();
    while (std::chrono::steady_clock::now() < stop_at) {
      const int burst = std::uniform_int_distribution<int>(1, 100)(random);
      for (int i = 0; i < burst; ++i) {
        while (!ring->try_push(test::make_checked(pushed))) std::this_thread::yield();
        pushed_sum += pushed;
        ++pushed;
      }
    }
    producer_done.store(true, std::memory_order_release);
  });

  std::uint64_t popped = 0;
  std::uint64_t popped_sum = 0;
  std::uint64_t disorder = 0;
  std::uint64_t torn = 0;
  std::mt19937 random(2);
  for (;;) {
    const bool done = producer_done.load(std::memory_order_acquire);
    const int burst = std::uniform_int_distribution<int>(1, 100)(random);
    int got = 0;
    test::CheckedValue value;
    while (got < burst && ring->try_pop(value)) {
      if (value.sequence != popped) ++disorder;
      if (!test::is_consistent(value)) ++torn;
      popped_sum += value.sequence;
      ++popped;
      ++got;
    }
    if (done && got == 0) break;
  }
  producer.join();

  EXPECT_GT(pushed, 1000U) << "the stress run did too little to mean anything";
  EXPECT_EQ(popped, pushed);
  EXPECT_EQ(popped_sum, pushed_sum);
  EXPECT_EQ(disorder, 0U);
  EXPECT_EQ(torn, 0U);
}

}  // namespace
}  // namespace lsre::rt
