// OverwritingRing<T, N>: a single-producer single-consumer ring whose producer
// never waits and never fails: when the ring is full the oldest element is
// overwritten. The consumer is told exactly how many elements it lost. For
// producers that must not be held up by a slow reader (a log or telemetry tap
// on the real-time thread).
//
// Each slot carries its own sequence (a per-slot seqlock): position p is being
// written while the slot's sequence is 2p+1 and complete at 2p+2. The consumer
// copies the slot and re-checks the sequence; a changed sequence means the
// producer lapped it, and the element counts as lost, never as read.
//
// Memory ordering: as Seqlock per slot (release fence after the odd sequence,
// release store of the even one; reader acquire load, relaxed payload, acquire
// fence, relaxed re-check). The write index is published with release after
// the slot's even sequence, so a consumer that acquires index p+1 sees slot p
// complete or newer, never older.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "lsre/rt/cache_line.hpp"
#include "lsre/rt/relaxed_atomic_copy.hpp"

namespace lsre::rt {

template <typename T, std::size_t N>
class OverwritingRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "OverwritingRing capacity must be a power of two >= 2");
  static_assert(std::is_trivially_copyable_v<T>, "the consumer copies slots while they may be overwritten");

 public:
  OverwritingRing() noexcept = default;
  OverwritingRing(const OverwritingRing&) = delete;
  OverwritingRing& operator=(const OverwritingRing&) = delete;

  /// Producer: appends `value`, overwriting the oldest element when full. Wait-free.
  void push(const T& value) noexcept {
    const std::uint64_t position = write_index_.load(std::memory_order_relaxed);
    Slot& slot = slots_[position & kMask];
    slot.sequence.store(2 * position + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    slot.payload.store(value);
    slot.sequence.store(2 * position + 2, std::memory_order_release);
    write_index_.store(position + 1, std::memory_order_release);
  }

  /// Consumer: copies the oldest element not yet overwritten into `out`; false
  /// when there is none. Elements skipped because they were overwritten are
  /// added to lost().
  bool try_pop(T& out) noexcept {
    for (;;) {
      const std::uint64_t write = write_index_.load(std::memory_order_acquire);
      if (read_index_ == write) return false;
      if (write - read_index_ > N) {  // lapped before we even looked
        lost_.fetch_add(write - N - read_index_, std::memory_order_relaxed);
        read_index_ = write - N;
      }
      const Slot& slot = slots_[read_index_ & kMask];
      const std::uint64_t expected = 2 * read_index_ + 2;
      const std::uint64_t before = slot.sequence.load(std::memory_order_acquire);
      if (before == expected) {
        const T value = slot.payload.load();
        std::atomic_thread_fence(std::memory_order_acquire);
        if (slot.sequence.load(std::memory_order_relaxed) == expected) {
          out = value;
          ++read_index_;
          return true;
        }
      }
      // The producer is rewriting or has rewritten this slot for a later
      // position: this element is gone.
      lost_.fetch_add(1, std::memory_order_relaxed);
      ++read_index_;
    }
  }

  /// Elements overwritten before the consumer could read them. Readable from any thread.
  [[nodiscard]] std::uint64_t lost() const noexcept { return lost_.load(std::memory_order_relaxed); }

  /// Elements ever pushed. Readable from any thread.
  [[nodiscard]] std::uint64_t pushed() const noexcept { return write_index_.load(std::memory_order_relaxed); }

  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return N; }

 private:
  static constexpr std::uint64_t kMask = N - 1;

  struct Slot {
    std::atomic<std::uint64_t> sequence{0};
    RelaxedAtomicCopy<T> payload;
  };

  alignas(kCacheLineSize) std::atomic<std::uint64_t> write_index_{0};
  alignas(kCacheLineSize) std::uint64_t read_index_ = 0;  // consumer-owned
  std::atomic<std::uint64_t> lost_{0};
  alignas(kCacheLineSize) std::array<Slot, N> slots_{};
};

}  // namespace lsre::rt
