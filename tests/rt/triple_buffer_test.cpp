// TripleBuffer: the reader gets the newest published value or nothing new,
// never a half-written buffer, and the buffers are built once, up front.
#include "lsre/rt/triple_buffer.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

#include "allocation_counter.hpp"
#include "stress.hpp"

namespace lsre::rt {
namespace {

/// A frame-like payload: a header and a body filled from the header.
struct Frame {
  explicit Frame(std::size_t size) : pixels(size, 0) {}
  std::uint64_t sequence = 0;
  std::vector<std::uint8_t> pixels;

  void fill(std::uint64_t new_sequence) {
    sequence = new_sequence;
    for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<std::uint8_t>(new_sequence * 31 + i);
  }
  [[nodiscard]] bool intact() const {
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      if (pixels[i] != static_cast<std::uint8_t>(sequence * 31 + i)) return false;
    }
    return true;
  }
};

TEST(TripleBuffer, ReaderSeesOnlyTheNewestPublishedValue) {
  TripleBuffer<int> buffer(0);
  EXPECT_FALSE(buffer.update()) << "nothing published yet";
  buffer.write(1);
  buffer.write(2);
  EXPECT_TRUE(buffer.update());
  EXPECT_EQ(buffer.read_buffer(), 2) << "an unread older value is dropped";
  EXPECT_FALSE(buffer.update()) << "the same value is not reported twice";
  EXPECT_EQ(buffer.read_buffer(), 2);
  buffer.write(3);
  EXPECT_TRUE(buffer.update());
  EXPECT_EQ(buffer.read_buffer(), 3);
}

TEST(TripleBuffer, WritingInPlaceAllocatesNothing) {
  TripleBuffer<Frame> buffer(std::size_t{4096});
  test::AllocationCounter counter;
  for (std::uint64_t i = 1; i <= 100; ++i) {
    buffer.write_buffer().fill(i);
    buffer.publish();
    ASSERT_TRUE(buffer.update());
    ASSERT_EQ(buffer.read_buffer().sequence, i);
  }
  EXPECT_EQ(counter.allocations_on_this_thread(), 0U);
}

TEST(TripleBuffer, TwoThreadsReadIntactIncreasingFrames) {
  auto buffer = std::make_unique<TripleBuffer<Frame>>(std::size_t{4096});
  std::atomic<bool> writer_done{false};
  std::uint64_t last_written = 0;

  std::thread writer([&] {
    const auto stop_at = std::chrono::steady_clock::now() + test::stress_duration();
    while (std::chrono::steady_clock::now() < stop_at) {
      buffer->write_buffer().fill(++last_written);
      buffer->publish();
    }
    writer_done.store(true, std::memory_order_release);
  });

  std::uint64_t frames_read = 0;
  std::uint64_t damaged = 0;
  std::uint64_t not_increasing = 0;
  std::uint64_t previous = 0;
  for (;;) {
    const bool done = writer_done.load(std::memory_order_acquire);
    if (buffer->update()) {
      const Frame& frame = buffer->read_buffer();
      if (!frame.intact()) ++damaged;
      if (frame.sequence <= previous) ++not_increasing;
      previous = frame.sequence;
      ++frames_read;
    } else if (done) {
      break;
    }
  }
  writer.join();

  EXPECT_GT(frames_read, 10U);
  EXPECT_EQ(damaged, 0U) << "the reader saw a buffer the writer was filling";
  EXPECT_EQ(not_increasing, 0U);
  EXPECT_EQ(previous, last_written) << "the newest frame must reach the reader";
}

}  // namespace
}  // namespace lsre::rt
