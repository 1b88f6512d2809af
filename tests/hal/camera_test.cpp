// Camera replay from an image folder (lockstep, RGB order, sizes, unreadable
// files) and the health flags the tick checks: no frame, stale, frozen,
// black, saturated, wrong size.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "lsre/hal/camera_health.hpp"
#include "lsre/hal/image_directory_source.hpp"

namespace lsre::hal {
namespace {

constexpr std::int64_t kMillisecond = 1'000'000;

class CameraReplay : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ =
        std::filesystem::temp_directory_path() / ("lsre_camera_" + std::to_string(getpid()) + "_" +
                                                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  /// Writes frame `index` as PNG, filled with the RGB colour (r, g, b).
  void write_image(int index, int width, int height, int r, int g, int b) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", index);
    cv::imwrite((directory_ / name).string(), cv::Mat(height, width, CV_8UC3, cv::Scalar(b, g, r)));  // OpenCV is BGR
  }

  std::filesystem::path directory_;
};

TEST_F(CameraReplay, PublishesEachImageInOrderAsRgb) {
  write_image(1, 64, 64, 0, 100, 200);  // written out of order: the source sorts by name
  write_image(0, 64, 64, 200, 100, 0);
  write_image(2, 64, 64, 10, 20, 30);
  ImageDirectorySource source(directory_, 64, 64);
  ASSERT_EQ(source.image_count(), 3U);
  auto& frames = source.frames();
  EXPECT_FALSE(frames.update()) << "nothing published before next()";

  ASSERT_TRUE(source.next(1000 * kMillisecond));
  ASSERT_TRUE(frames.update());
  const CameraFrame& first = frames.read_buffer();
  EXPECT_EQ(first.sequence, 1U);
  EXPECT_EQ(first.capture_ns, 1000 * kMillisecond);
  EXPECT_FALSE(first.wrong_size);
  EXPECT_EQ(first.pixels[0], 200) << "R first";
  EXPECT_EQ(first.pixels[1], 100);
  EXPECT_EQ(first.pixels[2], 0);

  ASSERT_TRUE(source.next(1100 * kMillisecond));
  ASSERT_TRUE(source.next(1200 * kMillisecond));
  ASSERT_TRUE(frames.update());
  EXPECT_EQ(frames.read_buffer().sequence, 3U) << "the reader gets the newest";
  EXPECT_EQ(frames.read_buffer().pixels[0], 10);
  EXPECT_FALSE(source.next(1300 * kMillisecond)) << "end of the clip";
}

TEST_F(CameraReplay, AnImageOfAnotherSizeOrUnreadableIsFlaggedNotUsed) {
  write_image(0, 32, 32, 50, 50, 50);
  std::ofstream(directory_ / "000001.png") << "not a png";
  ImageDirectorySource source(directory_, 64, 64);
  CameraHealth health;
  ASSERT_TRUE(source.next(1000 * kMillisecond));
  source.frames().update();
  EXPECT_TRUE(source.frames().read_buffer().wrong_size);
  EXPECT_EQ(health.check(source.frames().read_buffer(), 1000 * kMillisecond), kCameraWrongSize);
  ASSERT_TRUE(source.next(1100 * kMillisecond));
  source.frames().update();
  EXPECT_TRUE(source.frames().read_buffer().wrong_size);
  EXPECT_EQ(source.unreadable_images(), 1U);
}

TEST_F(CameraReplay, AMissingOrEmptyFolderIsAClearError) {
  EXPECT_THROW(ImageDirectorySource(directory_, 64, 64), std::runtime_error) << "empty";
  EXPECT_THROW(ImageDirectorySource(directory_ / "absent", 64, 64), std::runtime_error);
}

CameraFrame filled(std::uint8_t level, std::uint64_t sequence, std::int64_t capture_ns) {
  CameraFrame frame(16, 16);
  std::fill(frame.pixels.begin(), frame.pixels.end(), level);
  frame.pixels[static_cast<std::size_t>(sequence % frame.pixels.size())] = static_cast<std::uint8_t>(level + 1);
  frame.sequence = sequence;
  frame.capture_ns = capture_ns;
  frame.summarise();
  return frame;
}

TEST(CameraHealth, FlagsEachFaultOnItsOwn) {
  CameraHealth health;
  EXPECT_EQ(health.check(CameraFrame(16, 16), 1), kCameraNoFrame);
  EXPECT_EQ(health.check(filled(120, 1, 1000 * kMillisecond), 1050 * kMillisecond), 0U);
  EXPECT_EQ(health.check(filled(120, 2, 1000 * kMillisecond), 1300 * kMillisecond), kCameraStale);
  EXPECT_EQ(CameraHealth().check(filled(2, 1, 1000 * kMillisecond), 1000 * kMillisecond), kCameraBlack);
  EXPECT_EQ(CameraHealth().check(filled(252, 1, 1000 * kMillisecond), 1000 * kMillisecond), kCameraSaturated);
}

TEST(CameraHealth, IdenticalNewFramesAreFrozenButARepeatedCheckIsNot) {
  CameraHealth health;
  CameraFrame frame = filled(100, 1, 1000 * kMillisecond);
  for (int tick = 0; tick < 10; ++tick) {
    EXPECT_EQ(health.check(frame, 1000 * kMillisecond), 0U) << "the same frame seen again is not a new frozen one";
  }
  for (std::uint64_t sequence = 2; sequence <= 5; ++sequence) {
    frame.sequence = sequence;  // new frames, same content
    const std::uint32_t faults = health.check(frame, 1000 * kMillisecond);
    EXPECT_EQ(faults, sequence < 5 ? 0U : static_cast<std::uint32_t>(kCameraFrozen)) << "frame " << sequence;
  }
  EXPECT_EQ(health.check(filled(100, 6, 1000 * kMillisecond), 1000 * kMillisecond), 0U) << "new content thaws it";
}

}  // namespace
}  // namespace lsre::hal
