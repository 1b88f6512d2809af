// VideoCaptureSource (see video_capture_source.hpp).
#include "lsre/hal/video_capture_source.hpp"

#include <algorithm>
#include <cctype>
#include <opencv2/videoio.hpp>
#include <stdexcept>

#include "lsre/rt/interruptible_sleep.hpp"
#include "lsre/rt/monotonic_clock.hpp"
#include "publish_image.hpp"

namespace lsre::hal {
namespace {
constexpr int kOpenTimeoutMs = 5000;
constexpr int kReadTimeoutMs = 2000;
}  // namespace

struct VideoCaptureSource::Device {
  cv::VideoCapture capture;
  cv::Mat image;  // reused: after the first frame, reading allocates nothing new
};

VideoBackend backend_for(const std::string& device) noexcept {
  if (device.find('!') != std::string::npos) return VideoBackend::gstreamer;
  const bool index = !device.empty() && std::all_of(device.begin(), device.end(), [](char c) {
    return std::isdigit(static_cast<unsigned char>(c)) != 0;
  });
  if (index || device.rfind("/dev/video", 0) == 0) return VideoBackend::v4l2;
  return VideoBackend::ffmpeg;
}

VideoCaptureSource::VideoCaptureSource(VideoCaptureOptions options)
    : CameraSource(checked_frame_width(options.width, options.height, ("camera '" + options.device + "'").c_str()),
                   options.height),
      options_(std::move(options)),
      device_(std::make_unique<Device>()),
      backoff_(options_.first_retry_ns, options_.max_retry_ns) {
  if (options_.device.empty()) throw std::invalid_argument("camera: the device string is empty");
  if (backend_for(options_.device) == VideoBackend::v4l2 && options_.device.rfind("/dev/", 0) != 0) {
    if (options_.device.size() > 4) throw std::invalid_argument("camera '" + options_.device + "': not a device index");
    device_index_ = std::stoi(options_.device);
  }
}

VideoCaptureSource::~VideoCaptureSource() = default;

bool VideoCaptureSource::open() {
  cv::VideoCapture& capture = device_->capture;
  switch (backend_for(options_.device)) {
    case VideoBackend::gstreamer:
      capture.open(options_.device, cv::CAP_GSTREAMER);
      break;
    case VideoBackend::ffmpeg:
      // Bounded, so that a stream that hangs is a lost device, not a camera thread stuck for ever.
      capture.open(options_.device, cv::CAP_FFMPEG,
                   {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, kOpenTimeoutMs, cv::CAP_PROP_READ_TIMEOUT_MSEC, kReadTimeoutMs});
      break;
    case VideoBackend::v4l2: {
      if (device_index_ >= 0) {
        capture.open(device_index_, cv::CAP_V4L2);
      } else {
        capture.open(options_.device, cv::CAP_V4L2);
      }
      if (capture.isOpened()) {  // ask for the configured mode; the size check catches a refusal
        capture.set(cv::CAP_PROP_FRAME_WIDTH, options_.width);
        capture.set(cv::CAP_PROP_FRAME_HEIGHT, options_.height);
        capture.set(cv::CAP_PROP_FPS, options_.frames_per_second);
        capture.set(cv::CAP_PROP_BUFFERSIZE, 1);  // the newest frame, not one queued frames ago
      }
      break;
    }
  }
  return capture.isOpened();
}

CaptureStatus VideoCaptureSource::capture(const std::atomic<bool>& stop) {
  if (!counters_.open.load(std::memory_order_relaxed)) {
    const bool retry = ever_opened_or_failed_;
    ever_opened_or_failed_ = true;
    bool opened = false;
    try {
      opened = open();
    } catch (const std::exception&) {  // OpenCV throws for some devices; a failed open like any other
      opened = false;
    }
    if (!opened) {
      counters_.failed_opens.fetch_add(1, std::memory_order_relaxed);
      return rt::sleep_unless_stopped(backoff_.next_delay_ns(), stop) ? CaptureStatus::reconnecting
                                                                      : CaptureStatus::stopped;
    }
    if (retry) counters_.reconnects.fetch_add(1, std::memory_order_relaxed);
    counters_.open.store(true, std::memory_order_relaxed);
  }
  if (!device_->capture.read(device_->image) || device_->image.empty()) {
    // Unplugged, driver error, pipeline ended: start over from opening it.
    device_->capture.release();
    counters_.open.store(false, std::memory_order_relaxed);
    counters_.lost.fetch_add(1, std::memory_order_relaxed);
    return rt::sleep_unless_stopped(backoff_.next_delay_ns(), stop) ? CaptureStatus::reconnecting
                                                                    : CaptureStatus::stopped;
  }
  backoff_.reset();
  // Stamped when read: V4L2 and GStreamer stamps are in clocks of their own.
  publish_image(device_->image, rt::monotonic_now_ns(), ++sequence_, frames_, history_);
  counters_.frames.fetch_add(1, std::memory_order_relaxed);
  return CaptureStatus::frame;
}

}  // namespace lsre::hal
