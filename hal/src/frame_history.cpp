// FrameHistory (see frame_history.hpp).
#include "lsre/hal/frame_history.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace lsre::hal {
namespace {

constexpr std::size_t kWordBytes = sizeof(std::uint64_t);

}  // namespace

FrameHistory::FrameHistory(int width, int height, std::size_t capacity)
    : frame_bytes_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3),
      word_count_((frame_bytes_ + kWordBytes - 1) / kWordBytes),
      capacity_(capacity) {
  if (capacity == 0) throw std::invalid_argument("FrameHistory: a capacity of 0 frames keeps nothing");
  slots_ = std::make_unique<Slot[]>(capacity);
  for (std::size_t i = 0; i < capacity; ++i) {
    slots_[i].words = std::make_unique<std::atomic<std::uint64_t>[]>(word_count_);
    for (std::size_t w = 0; w < word_count_; ++w) slots_[i].words[w].store(0, std::memory_order_relaxed);
  }
}

void FrameHistory::record(const CameraFrame& frame) noexcept {
  if (frame.wrong_size || frame.sequence == 0 || frame.pixels.size() != frame_bytes_) return;
  Slot& slot = slots_[frame.sequence % capacity_];
  slot.state.store(2 * frame.sequence + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  const std::uint8_t* bytes = frame.pixels.data();
  for (std::size_t w = 0; w < word_count_; ++w) {
    std::uint64_t word = 0;
    std::memcpy(&word, bytes + w * kWordBytes, std::min(kWordBytes, frame_bytes_ - w * kWordBytes));
    slot.words[w].store(word, std::memory_order_relaxed);
  }
  slot.state.store(2 * frame.sequence + 2, std::memory_order_release);
}

bool FrameHistory::copy_out(std::uint64_t sequence, std::uint8_t* pixels) const noexcept {
  if (sequence == 0) return false;
  const Slot& slot = slots_[sequence % capacity_];
  const std::uint64_t complete = 2 * sequence + 2;
  if (slot.state.load(std::memory_order_acquire) != complete) return false;
  for (std::size_t w = 0; w < word_count_; ++w) {
    const std::uint64_t word = slot.words[w].load(std::memory_order_relaxed);
    std::memcpy(pixels + w * kWordBytes, &word, std::min(kWordBytes, frame_bytes_ - w * kWordBytes));
  }
  std::atomic_thread_fence(std::memory_order_acquire);
  return slot.state.load(std::memory_order_relaxed) == complete;
}

}  // namespace lsre::hal
