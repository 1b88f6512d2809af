// SpscRing<T, N>: a bounded single-producer single-consumer queue with no heap.
// The daemon's tick hands each risk report to the publisher thread through one.
//
// Indices count up forever and are masked into the slot array (N is a power of
// two), so all N slots are usable. Each index lives on its own cache line and
// each side keeps a private cached copy of the other side's index, refreshed
// only when the ring looks full (producer) or empty (consumer): in steady
// state a push or pop touches no line that the other thread writes.
//
// Memory ordering: the producer writes the slot, then publishes the write
// index with release; the consumer reads the write index with acquire before
// reading the slot. Symmetrically, the consumer publishes the read index with
// release after moving the value out, and the producer acquires it before
// reusing a slot.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "lsre/rt/cache_line.hpp"

namespace lsre::rt {

template <typename T, std::size_t N>
class SpscRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "SpscRing capacity must be a power of two >= 2");
  static_assert(std::is_nothrow_default_constructible_v<T>, "slots are default-constructed up front");
  static_assert(std::is_nothrow_move_assignable_v<T>, "push and pop must not throw");

 public:
  SpscRing() noexcept = default;
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  /// Producer: appends a copy of `value`; false when full.
  bool try_push(const T& value) noexcept(std::is_nothrow_copy_assignable_v<T>) { return push(value); }

  /// Producer: appends `value`, moving from it only when there is room: on
  /// false the caller still holds it and may retry.
  bool try_push(T&& value) noexcept { return push(std::move(value)); }

  /// Consumer: moves the oldest element into `out`; false when empty.
  bool try_pop(T& out) noexcept {
    const std::uint64_t read = read_index_.load(std::memory_order_relaxed);
    if (read == cached_write_index_) {
      cached_write_index_ = write_index_.load(std::memory_order_acquire);
      if (read == cached_write_index_) return false;
    }
    out = std::move(slots_[read & kMask]);
    read_index_.store(read + 1, std::memory_order_release);
    return true;
  }

  /// Elements in the ring at some instant during the call; exact only when
  /// called by one side while the other is idle.
  [[nodiscard]] std::size_t size_approx() const noexcept {
    // The write index first: the read index loaded after it can only be
    // newer, so the difference never exceeds N (it may go below 0: clamped).
    const std::uint64_t write = write_index_.load(std::memory_order_acquire);
    const std::uint64_t read = read_index_.load(std::memory_order_acquire);
    return write >= read ? static_cast<std::size_t>(write - read) : 0;
  }

  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return N; }

 private:
  static constexpr std::uint64_t kMask = N - 1;

  template <typename U>
  bool push(U&& value) {
    const std::uint64_t write = write_index_.load(std::memory_order_relaxed);
    if (write - cached_read_index_ == N) {
      cached_read_index_ = read_index_.load(std::memory_order_acquire);
      if (write - cached_read_index_ == N) return false;
    }
    slots_[write & kMask] = std::forward<U>(value);
    write_index_.store(write + 1, std::memory_order_release);
    return true;
  }

  alignas(kCacheLineSize) std::atomic<std::uint64_t> write_index_{0};
  alignas(kCacheLineSize) std::uint64_t cached_read_index_ = 0;  // producer's private copy
  alignas(kCacheLineSize) std::atomic<std::uint64_t> read_index_{0};
  alignas(kCacheLineSize) std::uint64_t cached_write_index_ = 0;  // consumer's private copy
  alignas(kCacheLineSize) std::array<T, N> slots_{};
};

}  // namespace lsre::rt
