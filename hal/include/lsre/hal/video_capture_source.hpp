// VideoCaptureSource: a live camera through OpenCV's VideoCapture: a V4L2
// device ("/dev/video0" or "0"), a GStreamer pipeline ending in appsink (any
// string with a '!'), or anything else FFmpeg opens (a file, an RTSP URL).
// Frames are stamped when read, so the device should not queue them: V4L2
// is asked for one buffer, and a GStreamer pipeline should end in
// `appsink drop=true max-buffers=1`. Streams opened through FFmpeg time out
// (5 s to open, 2 s per frame) rather than block the camera thread.
// When the device cannot be opened, or stops delivering, it is released and
// reopened with back-off, for as long as the daemon runs: a camera that comes
// back is picked up, and meanwhile the tick sees no new frames (stale, FAULT).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "lsre/hal/camera_source.hpp"
#include "lsre/hal/reconnect_backoff.hpp"

namespace lsre::hal {

struct VideoCaptureOptions {
  std::string device;
  int width = 0;  ///< the configured size: asked of V4L2 devices, checked for all
  int height = 0;
  double frames_per_second = 10.0;            ///< asked of V4L2 devices
  std::int64_t first_retry_ns = 200'000'000;  ///< reopen back-off: 0.2 s doubling ...
  std::int64_t max_retry_ns = 5'000'000'000;  ///< ... to 5 s
};

/// Which OpenCV backend a device string selects.
enum class VideoBackend : std::uint8_t { v4l2, gstreamer, ffmpeg };
[[nodiscard]] VideoBackend backend_for(const std::string& device) noexcept;

/// Counters for the health topic (relaxed atomics, written by the camera thread).
struct VideoCaptureCounters {
  std::atomic<std::uint64_t> frames{0};
  std::atomic<std::uint64_t> failed_opens{0};
  std::atomic<std::uint64_t> lost{0};        ///< times a device that was delivering stopped
  std::atomic<std::uint64_t> reconnects{0};  ///< successful opens after a loss or a failed open
  std::atomic<bool> open{false};
};

class VideoCaptureSource : public CameraSource {
 public:
  /// Does not open the device yet: the first capture() does, so that a camera
  /// still booting does not stop the daemon. Throws std::invalid_argument for
  /// an empty device string, a device index above 9999 or a size outside 1..8192.
  explicit VideoCaptureSource(VideoCaptureOptions options);
  ~VideoCaptureSource() override;

  /// Reads the next frame (blocking until the device delivers one), or
  /// reopens the device after the back-off delay.
  CaptureStatus capture(const std::atomic<bool>& stop) override;

  [[nodiscard]] const VideoCaptureCounters& counters() const noexcept { return counters_; }

 private:
  bool open();

  struct Device;  // cv::VideoCapture and its reused image, kept out of this header
  VideoCaptureOptions options_;
  std::unique_ptr<Device> device_;
  ReconnectBackoff backoff_;
  int device_index_ = -1;  // for "0", "1", ...: /dev/videoN by number
  bool ever_opened_or_failed_ = false;
  std::uint64_t sequence_ = 0;
  VideoCaptureCounters counters_;
};

}  // namespace lsre::hal
