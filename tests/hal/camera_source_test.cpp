// Camera sources on their threads: paced replay at the clip's frame times,
// and live capture through OpenCV's VideoCapture, from a real video file and
// a real GStreamer pipeline, including losing the device and reconnecting.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <thread>
#include <vector>

#include "lsre/hal/camera_thread.hpp"
#include "lsre/hal/image_directory_source.hpp"
#include "lsre/hal/video_capture_source.hpp"
#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::hal {
namespace {

constexpr std::int64_t kMillisecond = 1'000'000;

class CameraSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ =
        std::filesystem::temp_directory_path() / ("lsre_camera_source_" + std::to_string(getpid()) + "_" +
                                                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  /// An MJPEG AVI of `count` frames; frame i is the BGR colour (20 + 30 i, 100, 200).
  std::string write_video(const std::string& name, int count, int width = 64, int height = 48) {
    const std::string path = (directory_ / name).string();
    cv::VideoWriter writer(path, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0,
                           cv::Size(width, height));
    EXPECT_TRUE(writer.isOpened()) << path;
    for (int i = 0; i < count; ++i) writer.write(cv::Mat(height, width, CV_8UC3, cv::Scalar(20 + 30 * i, 100, 200)));
    return path;
  }

  std::filesystem::path directory_;
};

VideoCaptureOptions options_for(const std::string& device, int width = 64, int height = 48) {
  VideoCaptureOptions options;
  options.device = device;
  options.width = width;
  options.height = height;
  options.first_retry_ns = kMillisecond;  // tests do not wait out a real back-off
  options.max_retry_ns = 4 * kMillisecond;
  return options;
}

/// Reads the newest frame after a capture() that published one.
const CameraFrame& newest(CameraSource& source) {
  EXPECT_TRUE(source.frames().update());
  return source.frames().read_buffer();
}

TEST_F(CameraSourceTest, PacedReplayPublishesEachFrameAtItsClipTime) {
  for (int i = 0; i < 4; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    cv::imwrite((directory_ / name).string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar(0, 0, 40 * i + 20)));
  }
  ImageDirectorySource source(directory_, 8, 8);
  source.pace_by({12.0, 12.05, 12.09, 12.19});  // uneven, and not starting at 0
  // The reader polls a latest-value buffer, so under load it may miss a
  // frame; what it does see must be in order and stamped at its clip time.
  const std::int64_t expected_offsets[] = {0, 50 * kMillisecond, 90 * kMillisecond, 190 * kMillisecond};
  std::int64_t first_capture_ns = 0;
  std::uint64_t last_sequence = 0;
  CameraThread thread(source);
  const std::int64_t give_up = rt::monotonic_now_ns() + 5'000 * kMillisecond;
  while (last_sequence < 4 && rt::monotonic_now_ns() < give_up) {
    if (!source.frames().update()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    const std::int64_t seen_at = rt::monotonic_now_ns();
    const CameraFrame& frame = source.frames().read_buffer();
    ASSERT_GT(frame.sequence, last_sequence);
    ASSERT_LE(frame.sequence, 4U);
    last_sequence = frame.sequence;
    const std::size_t index = frame.sequence - 1;
    EXPECT_EQ(frame.pixels[0], 40 * index + 20) << "frame " << index << " has its own image";
    if (index == 0) first_capture_ns = frame.capture_ns;
    if (first_capture_ns != 0) {
      EXPECT_EQ(frame.capture_ns - first_capture_ns, expected_offsets[index]) << "frame " << index << " stamp";
    }
    EXPECT_GE(seen_at, frame.capture_ns) << "frame " << index << " published before its time";
  }
  EXPECT_EQ(last_sequence, 4U) << "the last frame stays in the buffer";
  for (int i = 0; i < 200 && !thread.finished(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_TRUE(thread.finished()) << "the thread ends with the clip";
}

TEST_F(CameraSourceTest, PacingNeedsOneIncreasingTimePerImage) {
  cv::imwrite((directory_ / "000000.png").string(), cv::Mat(8, 8, CV_8UC3));
  cv::imwrite((directory_ / "000001.png").string(), cv::Mat(8, 8, CV_8UC3));
  ImageDirectorySource source(directory_, 8, 8);
  EXPECT_THROW(source.pace_by({0.0}), std::invalid_argument);
  EXPECT_THROW(source.pace_by({0.1, 0.0}), std::invalid_argument);
  EXPECT_THROW(source.pace_at(0.0), std::invalid_argument);
  EXPECT_NO_THROW(source.pace_by({0.0, 0.0}));
}

TEST(VideoCaptureBackend, FollowsTheDeviceString) {
  EXPECT_EQ(backend_for("0"), VideoBackend::v4l2);
  EXPECT_EQ(backend_for("/dev/video2"), VideoBackend::v4l2);
  EXPECT_EQ(backend_for("v4l2src device=/dev/video0 ! videoconvert ! appsink"), VideoBackend::gstreamer);
  EXPECT_EQ(backend_for("rtsp://10.0.0.2/front"), VideoBackend::ffmpeg);
  EXPECT_EQ(backend_for("/data/front.avi"), VideoBackend::ffmpeg);
  EXPECT_THROW(VideoCaptureSource(options_for("")), std::invalid_argument);
  EXPECT_THROW(VideoCaptureSource(options_for("0", 0, 48)), std::invalid_argument);
  EXPECT_THROW(VideoCaptureSource(options_for("123456")), std::invalid_argument);
}

TEST_F(CameraSourceTest, AVideoFileIsReadAsRgbFramesAndReopenedWhenItEnds) {
  VideoCaptureSource source(options_for(write_video("front.avi", 3)));
  const std::atomic<bool> stop{false};
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(source.capture(stop), CaptureStatus::frame) << i;
    const CameraFrame& frame = newest(source);
    EXPECT_FALSE(frame.wrong_size);
    EXPECT_EQ(frame.sequence, static_cast<std::uint64_t>(i + 1));
    EXPECT_NEAR(frame.pixels[0], 200, 4) << "R first (the writer's BGR reversed)";
    EXPECT_NEAR(frame.pixels[2], 20 + 30 * i, 4);
  }
  // The end of the file is a device that stopped delivering.
  EXPECT_EQ(source.capture(stop), CaptureStatus::reconnecting);
  EXPECT_EQ(source.counters().lost.load(), 1U);
  EXPECT_FALSE(source.counters().open.load());
  ASSERT_EQ(source.capture(stop), CaptureStatus::frame);
  EXPECT_EQ(source.counters().reconnects.load(), 1U);
  EXPECT_NEAR(newest(source).pixels[2], 20, 4) << "reopened from its first frame";
  EXPECT_EQ(source.counters().frames.load(), 4U);
}

TEST_F(CameraSourceTest, AMissingDeviceIsRetriedUntilItAppears) {
  const std::string path = (directory_ / "late.avi").string();
  VideoCaptureSource source(options_for(path));
  const std::atomic<bool> stop{false};
  EXPECT_EQ(source.capture(stop), CaptureStatus::reconnecting);
  EXPECT_EQ(source.capture(stop), CaptureStatus::reconnecting);
  EXPECT_EQ(source.counters().failed_opens.load(), 2U);
  EXPECT_FALSE(source.frames().update()) << "nothing published while the device is missing";
  write_video("late.avi", 2);
  ASSERT_EQ(source.capture(stop), CaptureStatus::frame);
  EXPECT_EQ(source.counters().reconnects.load(), 1U);
  EXPECT_TRUE(source.counters().open.load());
}

TEST_F(CameraSourceTest, ACameraOfAnotherSizeIsFlagged) {
  VideoCaptureSource source(options_for(write_video("small.avi", 1, 32, 24)));
  const std::atomic<bool> stop{false};
  ASSERT_EQ(source.capture(stop), CaptureStatus::frame);
  EXPECT_TRUE(newest(source).wrong_size);
}

TEST(VideoCaptureGstreamer, APipelineDeliversItsFramesThenEnds) {
  VideoCaptureSource source(
      options_for("videotestsrc num-buffers=3 pattern=white ! video/x-raw,format=BGR,width=64,height=48 ! appsink"));
  const std::atomic<bool> stop{false};
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(source.capture(stop), CaptureStatus::frame) << "frame " << i << " (gstreamer1.0-plugins-base installed?)";
    const CameraFrame& frame = newest(source);
    EXPECT_FALSE(frame.wrong_size);
    EXPECT_GT(frame.mean_level, 230.0F);
  }
  EXPECT_EQ(source.capture(stop), CaptureStatus::reconnecting);
  EXPECT_EQ(source.counters().lost.load(), 1U);
}

TEST(VideoCaptureGstreamer, ALiveCameraOnItsThreadKeepsTheBufferFreshAndStops) {
  VideoCaptureSource source(options_for(
      "videotestsrc is-live=true pattern=ball ! video/x-raw,format=BGR,width=64,height=48,framerate=50/1 ! appsink"));
  std::uint64_t last_sequence = 0;
  int updates = 0;
  {
    CameraThread thread(source);
    const std::int64_t give_up = rt::monotonic_now_ns() + 10'000 * kMillisecond;
    while (updates < 5 && rt::monotonic_now_ns() < give_up) {
      if (source.frames().update()) {
        const CameraFrame& frame = source.frames().read_buffer();
        EXPECT_GT(frame.sequence, last_sequence);
        last_sequence = frame.sequence;
        ++updates;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    EXPECT_EQ(thread.failures(), 0U);
  }  // the destructor stops and joins the thread
  EXPECT_EQ(updates, 5);
  EXPECT_TRUE(source.counters().open.load());
}

}  // namespace
}  // namespace lsre::hal
