// A trivially copyable value stored as relaxed atomic 64-bit words.
//
// Seqlock readers read while a writer may be writing; with plain memory that
// is a data race (undefined behaviour, and ThreadSanitizer reports it). Copying
// word by word through relaxed atomics makes the racy copy well defined; the
// seqlock's sequence check then discards any copy that was torn. This is the
// construction H.-J. Boehm recommends in "Can seqlocks get along with
// programming language memory models?" (2012).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace lsre::rt {

template <typename T>
class RelaxedAtomicCopy {
  static_assert(std::is_trivially_copyable_v<T>, "RelaxedAtomicCopy needs a trivially copyable T");
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free);

 public:
  RelaxedAtomicCopy() noexcept { store(T{}); }

  /// Writes `value` word by word, each word a relaxed atomic store.
  void store(const T& value) noexcept {
    std::uint64_t words[kWordCount] = {};
    std::memcpy(words, &value, sizeof(T));
    for (std::size_t i = 0; i < kWordCount; ++i) words_[i].store(words[i], std::memory_order_relaxed);
  }

  /// Reads word by word, each word a relaxed atomic load. The result may be
  /// torn if a store runs concurrently; the caller detects that.
  [[nodiscard]] T load() const noexcept {
    std::uint64_t words[kWordCount];
    for (std::size_t i = 0; i < kWordCount; ++i) words[i] = words_[i].load(std::memory_order_relaxed);
    T value;
    std::memcpy(&value, words, sizeof(T));
    return value;
  }

 private:
  static constexpr std::size_t kWordCount = (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);
  std::atomic<std::uint64_t> words_[kWordCount];
};

}  // namespace lsre::rt
