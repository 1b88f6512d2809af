// FrameHistory: a frame kept is copied out byte for byte by its sequence
// number; one overwritten, never kept, wrong-sized or without a number is not
// there; recording allocates nothing; and, fuzz-style, a reader copying
// frames out while the camera thread laps the history at full speed never
// gets a torn frame: every copy it accepts is wholly the frame it named.
#include "lsre/hal/frame_history.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <thread>
#include <vector>

#include "allocation_counter.hpp"

namespace lsre::hal {
namespace {

/// A 5x3 frame (45 bytes: not a whole number of 8-byte words) filled from `sequence`.
CameraFrame frame_numbered(std::uint64_t sequence) {
  CameraFrame frame(5, 3);
  frame.sequence = sequence;
  for (std::size_t i = 0; i < frame.pixels.size(); ++i) frame.pixels[i] = static_cast<std::uint8_t>(sequence * 7 + i);
  return frame;
}

TEST(FrameHistory, KeepsTheLastFramesByTheirSequenceNumbers) {
  FrameHistory history(5, 3, 4);
  std::vector<std::uint8_t> out(45);
  EXPECT_FALSE(history.copy_out(1, out.data())) << "nothing recorded yet";
  for (std::uint64_t s = 1; s <= 6; ++s) history.record(frame_numbered(s));
  for (std::uint64_t s = 3; s <= 6; ++s) {
    ASSERT_TRUE(history.copy_out(s, out.data())) << s;
    EXPECT_EQ(out, frame_numbered(s).pixels) << "frame " << s;
  }
  EXPECT_FALSE(history.copy_out(2, out.data())) << "overwritten by frame 6";
  EXPECT_FALSE(history.copy_out(7, out.data())) << "not yet recorded";
  EXPECT_FALSE(history.copy_out(0, out.data())) << "0 is no frame";
  CameraFrame wrong = frame_numbered(7);
  wrong.wrong_size = true;
  history.record(wrong);
  EXPECT_FALSE(history.copy_out(7, out.data())) << "a wrong-sized frame is not an image";
  EXPECT_TRUE(history.copy_out(3, out.data())) << "a frame not kept leaves the one in its slot alone";
  EXPECT_THROW(FrameHistory(5, 3, 0), std::invalid_argument);
}

TEST(FrameHistory, RecordingAllocatesNothing) {
  FrameHistory history(64, 64, 8);
  CameraFrame big(64, 64);
  const test::AllocationCounter counter;
  for (std::uint64_t s = 1; s <= 100; ++s) {
    big.sequence = s;
    history.record(big);
  }
  EXPECT_EQ(counter.allocations_on_this_thread(), 0U);
}

TEST(FrameHistory, AReaderRacingTheCameraNeverGetsATornFrame) {
  constexpr std::uint64_t kFrames = 200'000;
  FrameHistory history(5, 3, 8);
  std::atomic<std::uint64_t> newest{0};
  std::thread camera([&] {
    for (std::uint64_t s = 1; s <= kFrames; ++s) {
      history.record(frame_numbered(s));
      newest.store(s, std::memory_order_release);
    }
  });
  std::mt19937_64 random(5);
  std::vector<std::uint8_t> out(45);
  std::uint64_t accepted = 0, refused = 0;
  while (newest.load(std::memory_order_acquire) < kFrames) {
    const std::uint64_t top = newest.load(std::memory_order_acquire);
    if (top == 0) continue;
    const std::uint64_t wanted =
        top - std::min<std::uint64_t>(top - 1, random() % 10);  // in, or just out of, the history
    if (history.copy_out(wanted, out.data())) {
      ++accepted;
      ASSERT_EQ(out, frame_numbered(wanted).pixels) << "a torn or wrong frame accepted for " << wanted;
    } else {
      ++refused;
    }
  }
  camera.join();
  EXPECT_GT(accepted, 0U);
  EXPECT_GT(refused, 0U) << "the camera lapped the reader at least once";
}

}  // namespace
}  // namespace lsre::hal
