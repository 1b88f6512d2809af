// FixedArena: alignment, exhaustion without growth, reset reuse, and exactly
// one heap allocation in its whole life.
#include "lsre/rt/fixed_arena.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <string>

#include "allocation_counter.hpp"

namespace lsre::rt {
namespace {

bool aligned_to(const void* pointer, std::size_t alignment) {
  return reinterpret_cast<std::uintptr_t>(pointer) % alignment == 0;
}

TEST(FixedArena, AlignsEveryAllocation) {
  FixedArena arena(4096);
  ASSERT_NE(arena.allocate(1, 1), nullptr);
  for (std::size_t alignment : {2U, 8U, 16U, 64U, 256U}) {
    void* pointer = arena.allocate(3, alignment);
    ASSERT_NE(pointer, nullptr);
    EXPECT_TRUE(aligned_to(pointer, alignment)) << "alignment " << alignment;
  }
  EXPECT_EQ(arena.allocate(8, 3), nullptr) << "3 is not a power of two";
  EXPECT_EQ(arena.allocate(8, 0), nullptr);
}

TEST(FixedArena, RefusesWhatDoesNotFitAndNeverGrows) {
  FixedArena arena(1024);
  EXPECT_NE(arena.allocate(1000, 8), nullptr);
  EXPECT_EQ(arena.allocate(100, 8), nullptr);
  EXPECT_EQ(arena.allocate(SIZE_MAX, 1), nullptr) << "an overflowing request must fail, not wrap";
  EXPECT_TRUE(arena.allocate_array<float>(SIZE_MAX / 2).empty());
  EXPECT_LE(arena.used(), arena.capacity());
  EXPECT_EQ(arena.capacity(), 1024U);
}

TEST(FixedArena, ArraysAreZeroedAndResetReusesTheSameMemory) {
  FixedArena arena(1 << 16);
  auto first = arena.allocate_array<float>(1000, 64);
  ASSERT_EQ(first.size(), 1000U);
  EXPECT_TRUE(aligned_to(first.data(), 64));
  for (float value : first) EXPECT_EQ(value, 0.0F);
  first[5] = 42.0F;
  const std::size_t used = arena.used();
  EXPECT_GE(used, 4000U);

  arena.reset();
  EXPECT_EQ(arena.used(), 0U);
  EXPECT_EQ(arena.high_water_mark(), used);
  auto second = arena.allocate_array<float>(1000, 64);
  EXPECT_EQ(second.data(), first.data());
  EXPECT_EQ(second[5], 0.0F) << "allocate_array value-initialises";
}

TEST(FixedArena, TakesNoHeapAllocationForItsWholeLife) {
  test::AllocationCounter counter;
  {
    FixedArena arena(1 << 20);
    for (int round = 0; round < 10; ++round) {
      for (int i = 0; i < 100; ++i) ASSERT_FALSE(arena.allocate_array<double>(100).empty());
      arena.reset();
    }
  }
  EXPECT_EQ(counter.allocations_on_this_thread(), 0U) << "the block is a mapping of its own";
}

TEST(FixedArena, LargeArenasStartOnAHugePageBoundary) {
  FixedArena arena(5 << 20);
  auto values = arena.allocate_array<float>((5 << 20) / sizeof(float), 64);
  ASSERT_EQ(values.size(), (5U << 20) / sizeof(float)) << "the whole capacity is usable";
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(values.data()) % (2U << 20), 0U);
  std::fill(values.begin(), values.end(), 1.0F);  // every page is mapped, and now backed

  std::ifstream setting("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  std::getline(setting, modes);
  if (modes.find("[never]") != std::string::npos || modes.empty()) {
    GTEST_SKIP() << "transparent huge pages are off here: '" << modes << "'";
  }
  // Two whole 2 MiB pages lie inside a 5 MiB arena that starts on a boundary.
  EXPECT_GE(arena.huge_page_bytes(), 2U << 20) << "the kernel says '" << modes << "'";
  EXPECT_LE(arena.huge_page_bytes(), 5U << 20) << "no more than the arena holds";
}

}  // namespace
}  // namespace lsre::rt
