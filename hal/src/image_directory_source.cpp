// ImageDirectorySource (see image_directory_source.hpp).
#include "lsre/hal/image_directory_source.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lsre/rt/interruptible_sleep.hpp"
#include "lsre/rt/monotonic_clock.hpp"
#include "image_decoding.hpp"
#include "publish_image.hpp"

namespace lsre::hal {

ImageDirectorySource::ImageDirectorySource(const std::filesystem::path& directory, int width, int height)
    : CameraSource(width, height), directory_(directory) {
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(directory, error)) {
    const std::string extension = entry.path().extension().string();
    if (entry.is_regular_file() && (extension == ".png" || extension == ".jpg")) images_.push_back(entry.path());
  }
  if (error) throw std::runtime_error(directory.string() + ": cannot list the camera folder: " + error.message());
  if (images_.empty()) throw std::runtime_error(directory.string() + ": no .png or .jpg images");
  std::sort(images_.begin(), images_.end());
  pace_at(10.0);
}

bool ImageDirectorySource::next(std::int64_t capture_ns) {
  if (position_ == images_.size()) return false;
  const cv::Mat image = decode_image_file(images_[position_++]);
  if (image.empty()) unreadable_.fetch_add(1, std::memory_order_relaxed);
  publish_image(image, capture_ns, ++sequence_, frames_, history_);
  return true;
}

void ImageDirectorySource::pace_at(double frames_per_second) {
  if (!(frames_per_second > 0.0) || !std::isfinite(frames_per_second)) {
    throw std::invalid_argument(directory_.string() + ": replay rate must be above 0 frames per second");
  }
  std::vector<double> times(images_.size());
  for (std::size_t i = 0; i < times.size(); ++i) times[i] = static_cast<double>(i) / frames_per_second;
  pace_by(times);
}

void ImageDirectorySource::pace_by(const std::vector<double>& frame_times_s) {
  if (frame_times_s.size() != images_.size()) {
    throw std::invalid_argument(directory_.string() + ": " + std::to_string(frame_times_s.size()) +
                                " frame times for " + std::to_string(images_.size()) + " images");
  }
  std::vector<std::int64_t> offsets(frame_times_s.size());
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    const double relative = frame_times_s[i] - frame_times_s.front();
    constexpr double kLongestClipSeconds = 1e6;  // keeps the nanoseconds far inside int64
    if (!std::isfinite(relative) || relative > kLongestClipSeconds ||
        (i > 0 && frame_times_s[i] < frame_times_s[i - 1])) {
      throw std::invalid_argument(directory_.string() + ": frame time " + std::to_string(i) +
                                  " is not finite, goes backwards or is over 10^6 s after the first");
    }
    offsets[i] = std::llround(relative * 1e9);
  }
  frame_offsets_ns_ = std::move(offsets);
}

CaptureStatus ImageDirectorySource::capture(const std::atomic<bool>& stop) {
  if (position_ == images_.size()) return CaptureStatus::end_of_stream;
  if (paced_start_ns_ == 0) paced_start_ns_ = rt::monotonic_now_ns();
  const std::int64_t due_ns = paced_start_ns_ + frame_offsets_ns_[position_];
  if (!rt::sleep_unless_stopped(due_ns - rt::monotonic_now_ns(), stop)) return CaptureStatus::stopped;
  next(due_ns);
  return CaptureStatus::frame;
}

}  // namespace lsre::hal
