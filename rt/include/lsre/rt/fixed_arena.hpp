// FixedArena: one block of memory taken at start-up, handed out by bumping a
// pointer. Engines size every buffer of a model when it is loaded and carve
// them from an arena, so the 100 ms path never touches the heap. The arena
// never grows: a request that does not fit returns null (or an empty span),
// and the caller reports the model as too large for the configured arena.
//
// An arena of 2 MiB or more is mapped on a 2 MiB boundary and advised as
// transparent huge pages. For the engine this is worth a third of the
// rollout: its 1.5 MB of weights are read once per rollout step from a 2 MB
// L2 cache, and on 4 KiB pages the physical pages fall unevenly on the
// cache's sets, so some sets overflow and those lines come from L3 each step.
// A huge page is physically contiguous and covers every set evenly.
//
// Single-threaded: an arena belongs to the thread that fills it at load time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <span>
#include <type_traits>

namespace lsre::rt {

class FixedArena {
 public:
  /// Maps `capacity_bytes` of anonymous memory, once (not from the heap).
  /// Throws std::bad_alloc when the system cannot give it: this happens at
  /// start-up, where failing loudly is right.
  explicit FixedArena(std::size_t capacity_bytes);
  ~FixedArena();
  FixedArena(const FixedArena&) = delete;
  FixedArena& operator=(const FixedArena&) = delete;

  /// `bytes` aligned to `alignment` (a power of two), or null when the rest of
  /// the arena is too small or `alignment` is not a power of two.
  [[nodiscard]] void* allocate(std::size_t bytes, std::size_t alignment) noexcept;

  /// `count` value-initialised elements of a trivially destructible T (reset()
  /// runs no destructors), aligned for T or to `alignment` when that is larger
  /// (64 suits SIMD loads); an empty span when they do not fit.
  template <typename T>
  [[nodiscard]] std::span<T> allocate_array(std::size_t count, std::size_t alignment = alignof(T)) noexcept {
    static_assert(std::is_trivially_destructible_v<T>, "reset() would skip T's destructor");
    static_assert(std::is_nothrow_default_constructible_v<T>);
    if (count > capacity_ / sizeof(T)) return {};
    void* memory = allocate(count * sizeof(T), alignment < alignof(T) ? alignof(T) : alignment);
    if (memory == nullptr) return {};
    T* first = static_cast<T*>(memory);
    std::uninitialized_value_construct_n(first, count);
    return {first, count};
  }

  /// Forgets every allocation; the same memory is handed out again.
  void reset() noexcept { used_ = 0; }

  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  [[nodiscard]] std::size_t used() const noexcept { return used_; }
  /// The most ever in use at once: tells how large the arena needs to be.
  [[nodiscard]] std::size_t high_water_mark() const noexcept { return high_water_mark_; }

  /// How much of the arena the kernel backs with huge pages now, from
  /// /proc/self/smaps (0 when it cannot tell). Reads a file: for start-up
  /// logs and benchmarks, not for the 100 ms path. Pages are only backed once
  /// touched, and the kernel falls back to 4 KiB pages silently when
  /// transparent huge pages are off or memory is fragmented. The kernel may
  /// merge the arena's mapping with a neighbour of the same kind (another
  /// arena): the count is then the merged mapping's, capped at capacity().
  [[nodiscard]] std::size_t huge_page_bytes() const;

 private:
  std::byte* block_ = nullptr;
  std::size_t capacity_;
  std::size_t mapping_bytes_ = 0;  ///< the block rounded up to whole pages: what munmap releases
  std::size_t used_ = 0;
  std::size_t high_water_mark_ = 0;
};

}  // namespace lsre::rt
