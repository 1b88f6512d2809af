// AllocationCounter: counts heap allocations made while it is alive, so a test
// can assert that a hot path allocates nothing.
//
// The test binary's allocation functions are interposed (malloc, calloc,
// realloc, the aligned forms; operator new reaches them through malloc). Under
// AddressSanitizer or ThreadSanitizer, which own malloc themselves, the
// sanitizer's allocation hook is used instead. Linking the
// lsre_allocation_counter object library into a test binary installs it.
#pragma once

#include <cstdint>

namespace lsre::test {

class AllocationCounter {
 public:
  AllocationCounter() noexcept;
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  /// Allocations by any thread since construction.
  [[nodiscard]] std::uint64_t allocations() const noexcept;
  /// Allocations by the constructing thread since construction.
  [[nodiscard]] std::uint64_t allocations_on_this_thread() const noexcept;

 private:
  std::uint64_t process_start_;
  std::uint64_t thread_start_;
};

}  // namespace lsre::test
