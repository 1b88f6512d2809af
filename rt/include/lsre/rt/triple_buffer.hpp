// TripleBuffer<T>: latest-value hand-over from one writer to one reader, for
// values too large to copy under a seqlock (camera frames). The writer fills
// a back buffer in place and publishes it; the reader takes the newest
// published buffer and reads it in place. Neither side ever waits or copies.
//
// Three buffers: one the writer owns, one the reader owns, and one in the
// middle. The middle buffer's index and a "fresh" bit are packed into one
// atomic byte, so a publish or a take is a single exchange.
//
// Memory ordering: both exchanges are acq_rel. The writer's release publishes
// its writes into the buffer it hands to the middle; the reader's acquire
// makes them visible before it reads. In the other direction, the reader's
// release (handing its old buffer back) orders its last reads of that buffer
// before the writer's acquire, so the writer never overwrites a buffer that is
// still being read.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

#include "lsre/rt/cache_line.hpp"

namespace lsre::rt {

template <typename T>
class TripleBuffer {
 public:
  /// Constructs the three buffers from the same arguments (for example a
  /// frame's width and height), so any memory they own is allocated here,
  /// at start-up, and never again.
  template <typename... Args>
  explicit TripleBuffer(const Args&... args) : buffers_{T(args...), T(args...), T(args...)} {}
  TripleBuffer(const TripleBuffer&) = delete;
  TripleBuffer& operator=(const TripleBuffer&) = delete;

  /// Writer: the buffer to fill. Stays the writer's until publish().
  [[nodiscard]] T& write_buffer() noexcept { return buffers_[writer_index_]; }

  /// Writer: makes the filled buffer the newest value and takes a free one.
  /// An unread older value is dropped: the reader wants the latest only.
  void publish() noexcept {
    const std::uint8_t previous = middle_.exchange(writer_index_ | kFreshBit, std::memory_order_acq_rel);
    writer_index_ = previous & kIndexMask;
  }

  /// Writer: copies `value` into the back buffer and publishes it.
  void write(const T& value) noexcept(std::is_nothrow_copy_assignable_v<T>) {
    write_buffer() = value;
    publish();
  }

  /// Reader: takes the newest published value if there is one not yet taken.
  /// Returns whether read_buffer() changed.
  bool update() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFreshBit) == 0) return false;
    const std::uint8_t previous = middle_.exchange(reader_index_, std::memory_order_acq_rel);
    reader_index_ = previous & kIndexMask;
    return true;
  }

  /// Reader: the value taken by the last update() (the constructed value
  /// before the first). Stays valid and unchanged until the next update().
  [[nodiscard]] const T& read_buffer() const noexcept { return buffers_[reader_index_]; }

 private:
  static constexpr std::uint8_t kIndexMask = 0b011;
  static constexpr std::uint8_t kFreshBit = 0b100;

  std::array<T, 3> buffers_;
  alignas(kCacheLineSize) std::uint8_t writer_index_ = 0;  // writer-owned
  alignas(kCacheLineSize) std::atomic<std::uint8_t> middle_{1};
  alignas(kCacheLineSize) std::uint8_t reader_index_ = 2;  // reader-owned
};

}  // namespace lsre::rt
