// Seqlock<T>: one writer publishes a small trivially copyable value (the ego
// state decoded from CAN); any number of readers take consistent copies
// without blocking the writer and without locks.
//
// Memory ordering (correct on ARM as on x86, after Boehm 2012):
//   writer: sequence := odd (relaxed); release fence; payload (relaxed words);
//           sequence := even (release).
//   reader: s1 := sequence (acquire); payload (relaxed words); acquire fence;
//           s2 := sequence (relaxed); the copy is good when s1 == s2 and even.
// The writer's release fence pairs with the reader's acquire fence: a reader
// that saw any payload word of a newer write also sees that write's odd
// sequence in s2, so a torn copy is always detected.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>

#include "lsre/rt/cache_line.hpp"
#include "lsre/rt/cpu_relax.hpp"
#include "lsre/rt/relaxed_atomic_copy.hpp"

namespace lsre::rt {

template <typename T>
class Seqlock {
 public:
  Seqlock() noexcept = default;
  explicit Seqlock(const T& initial) noexcept { payload_.store(initial); }
  Seqlock(const Seqlock&) = delete;
  Seqlock& operator=(const Seqlock&) = delete;

  /// Publishes `value`. Single writer only; wait-free.
  void store(const T& value) noexcept {
    const std::uint64_t sequence = sequence_.load(std::memory_order_relaxed);
    sequence_.store(sequence + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    payload_.store(value);
    sequence_.store(sequence + 2, std::memory_order_release);
  }

  /// Up to `attempts` tries at a consistent copy; empty when a write was in
  /// progress each time. The form for a real-time reader: it never waits on
  /// the writer, which may be preempted mid-write by that very reader.
  [[nodiscard]] std::optional<T> try_load(unsigned attempts = 1) const noexcept {
    for (unsigned attempt = 0; attempt < attempts; ++attempt) {
      if (auto value = try_load_once()) return value;
      cpu_relax();
    }
    return std::nullopt;
  }

  /// A consistent copy, retrying while the writer is mid-write. Only for a
  /// reader that cannot starve the writer: a SCHED_FIFO reader on the writer's
  /// CPU could spin forever while the preempted writer holds an odd sequence.
  [[nodiscard]] T load() const noexcept {
    for (;;) {
      if (auto value = try_load_once()) return *value;
      cpu_relax();
    }
  }

  /// Number of completed stores (the sequence halved): lets a reader tell a
  /// new value from one it has already seen.
  [[nodiscard]] std::uint64_t version() const noexcept { return sequence_.load(std::memory_order_acquire) / 2; }

 private:
  [[nodiscard]] std::optional<T> try_load_once() const noexcept {
    const std::uint64_t before = sequence_.load(std::memory_order_acquire);
    if (before & 1U) return std::nullopt;
    const T value = payload_.load();
    std::atomic_thread_fence(std::memory_order_acquire);
    const std::uint64_t after = sequence_.load(std::memory_order_relaxed);
    if (before != after) return std::nullopt;
    return value;
  }

  // Tests hold a write open, as a writer preempted between its two sequence
  // stores would, which no timing of real threads reproduces on demand.
  template <typename>
  friend struct SeqlockTestPeer;

  alignas(kCacheLineSize) std::atomic<std::uint64_t> sequence_{0};
  RelaxedAtomicCopy<T> payload_;
};

}  // namespace lsre::rt
