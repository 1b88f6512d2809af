// AllocationCounter: it sees deliberate allocations (through new, malloc and
// the standard library, on this thread and others), and it counts zero over a
// loop that drives every rt structure the way the 100 ms path will.
#include "allocation_counter.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "lsre/rt/fixed_arena.hpp"
#include "lsre/rt/latency_histogram.hpp"
#include "lsre/rt/overwriting_ring.hpp"
#include "lsre/rt/periodic_task.hpp"
#include "lsre/rt/seqlock.hpp"
#include "lsre/rt/spsc_ring.hpp"
#include "lsre/rt/triple_buffer.hpp"
#include "lsre/rt/watchdog.hpp"

namespace lsre::test {
namespace {

// Keeps the optimiser from deleting allocations whose results go unused.
template <typename T>
void keep(T&& value) {
  asm volatile("" : : "g"(&value) : "memory");
}

TEST(AllocationCounter, CatchesDeliberateAllocations) {
  AllocationCounter counter;
  auto* number = new int(42);
  keep(number);
  delete number;
  EXPECT_EQ(counter.allocations_on_this_thread(), 1U) << "operator new";

  void* block = std::malloc(100);
  keep(block);
  std::free(block);
  EXPECT_EQ(counter.allocations_on_this_thread(), 2U) << "malloc";

  std::string text(200, 'x');
  keep(text);
  EXPECT_EQ(counter.allocations_on_this_thread(), 3U) << "std::string beyond its small buffer";

  char* copy = strdup("copied inside libc");
  keep(copy);
  std::free(copy);
  EXPECT_EQ(counter.allocations_on_this_thread(), 4U) << "an allocation made inside libc";
}

TEST(AllocationCounter, SeparatesThisThreadFromOthers) {
  AllocationCounter counter;
  std::thread other([] {
    std::vector<int> values(1000, 1);
    keep(values);
  });
  other.join();
  EXPECT_GE(counter.allocations(), 1U) << "the other thread's vector counts for the process";
  // std::thread itself allocates its state on this thread.
  EXPECT_LT(counter.allocations_on_this_thread(), counter.allocations());
}

TEST(AllocationCounter, CountsZeroOverTheRtStructures) {
  struct Report {
    std::uint64_t sequence;
    double value;
  };
  auto ring = std::make_unique<rt::SpscRing<Report, 64>>();
  auto overwriting = std::make_unique<rt::OverwritingRing<Report, 64>>();
  auto seqlock = std::make_unique<rt::Seqlock<Report>>();
  auto triple = std::make_unique<rt::TripleBuffer<std::array<std::uint8_t, 4096>>>();
  auto histogram = std::make_unique<rt::LatencyHistogram>();
  rt::FixedArena arena(1 << 16);
  rt::Watchdog watchdog({}, {}, {});
  rt::Heartbeat& heartbeat = watchdog.register_task("tick", rt::kNanosecondsPerSecond);
  rt::PeriodicTask task({.period_ns = rt::kNanosecondsPerMillisecond, .budget_ns = rt::kNanosecondsPerMillisecond});

  AllocationCounter counter;
  task.run([&](const rt::Tick& tick) noexcept {
    Report report{tick.index, static_cast<double>(tick.index) * 0.5};
    ring->try_push(report);
    ring->try_pop(report);
    overwriting->push(report);
    overwriting->try_pop(report);
    seqlock->store(report);
    report = seqlock->load();
    triple->write_buffer()[0] = static_cast<std::uint8_t>(tick.index);
    triple->publish();
    triple->update();
    histogram->record(tick.start_ns - tick.release_ns);
    arena.reset();
    keep(arena.allocate_array<float>(256, 64));
    heartbeat.beat();
    if (tick.index == 200) task.request_stop();
  });
  const auto summary = task.start_jitter().summary();
  keep(summary);
  EXPECT_EQ(counter.allocations_on_this_thread(), 0U);
  EXPECT_EQ(task.counters().ticks, 201U);
}

}  // namespace
}  // namespace lsre::test
