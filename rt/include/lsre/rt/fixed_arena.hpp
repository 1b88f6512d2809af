// FixedArena: one block of memory taken at start-up, handed out by bumping a
// pointer. Engines size every buffer of a model when it is loaded and carve
// them from an arena, so the 100 ms path never touches the heap. The arena
// never grows: a request that does not fit returns null (or an empty span),
// and the caller reports the model as too large for the configured arena.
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
  /// Takes `capacity_bytes` from the heap, once. Throws std::bad_alloc when the
  /// heap cannot give it: this happens at start-up, where failing loudly is right.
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

 private:
  static constexpr std::align_val_t kBlockAlignment{64};

  std::byte* block_;
  std::size_t capacity_;
  std::size_t used_ = 0;
  std::size_t high_water_mark_ = 0;
};

}  // namespace lsre::rt
