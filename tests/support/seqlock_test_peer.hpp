// SeqlockTestPeer: holds a Seqlock's write open (odd sequence) and closes it,
// for tests of what a reader does when every attempt meets a writer mid-write
// (the writer thread preempted between its two sequence stores).
#pragma once

#include "lsre/rt/seqlock.hpp"

namespace lsre::rt {

template <typename T>
struct SeqlockTestPeer {
  /// The first half of store(): readers now see a write in progress.
  static void begin_write(Seqlock<T>& lock) noexcept {
    lock.sequence_.store(lock.sequence_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  /// The second half, with the payload left as it was.
  static void end_write(Seqlock<T>& lock) noexcept {
    lock.sequence_.store(lock.sequence_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  }
};

}  // namespace lsre::rt
