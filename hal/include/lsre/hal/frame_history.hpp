// FrameHistory: the last frames of one camera, kept for lsred's recorder.
// The camera's own thread copies each frame in as it publishes it, so the
// tick never copies an image for the recorder; the recorder's thread copies
// out, later, the frames the tick used (named by their sequence numbers).
//
// One producer (the camera thread, or the lockstep loop), one consumer (the
// recorder). Frame `s` lives in slot s % capacity; each slot is a seqlock: its
// state is 2s+1 while frame s is written and 2s+2 once it is complete. The
// consumer copies the slot and re-checks the state; a changed state means the
// camera has lapped the history and the frame is gone, never torn.
//
// Memory ordering: as rt::Seqlock per slot (release fence after the odd
// state, release store of the even one; the reader's acquire load, relaxed
// words, acquire fence, relaxed re-check). Pixels are stored as relaxed
// atomic 64-bit words, so that the racy copy is well defined.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "lsre/hal/camera_frame.hpp"

namespace lsre::hal {

class FrameHistory {
 public:
  /// Allocates `capacity` frames of width x height RGB, once. Throws
  /// std::invalid_argument for a capacity of 0.
  FrameHistory(int width, int height, std::size_t capacity);
  FrameHistory(const FrameHistory&) = delete;
  FrameHistory& operator=(const FrameHistory&) = delete;

  /// Producer: keeps `frame` (a published frame of this size). A frame
  /// flagged wrong_size, or without a sequence number, is not kept: its
  /// pixels are not an image. Wait-free; no allocation.
  void record(const CameraFrame& frame) noexcept;

  /// Consumer: copies frame `sequence` into `pixels` (width x height x 3
  /// bytes). False when it is not here: never recorded, or overwritten.
  bool copy_out(std::uint64_t sequence, std::uint8_t* pixels) const noexcept;

  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  [[nodiscard]] std::size_t frame_bytes() const noexcept { return frame_bytes_; }

 private:
  struct Slot {
    std::atomic<std::uint64_t> state{0};  // 0: empty
    std::unique_ptr<std::atomic<std::uint64_t>[]> words;
  };

  std::size_t frame_bytes_;
  std::size_t word_count_;
  std::size_t capacity_;
  std::unique_ptr<Slot[]> slots_;
};

}  // namespace lsre::hal
