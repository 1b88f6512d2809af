// ImageDirectorySource (see image_directory_source.hpp).
#include "lsre/hal/image_directory_source.hpp"

#include <algorithm>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace lsre::hal {

ImageDirectorySource::ImageDirectorySource(const std::filesystem::path& directory, int width, int height)
    : frames_(width, height) {
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(directory, error)) {
    const std::string extension = entry.path().extension().string();
    if (entry.is_regular_file() && (extension == ".png" || extension == ".jpg")) images_.push_back(entry.path());
  }
  if (error) throw std::runtime_error(directory.string() + ": cannot list the camera folder: " + error.message());
  if (images_.empty()) throw std::runtime_error(directory.string() + ": no .png or .jpg images");
  std::sort(images_.begin(), images_.end());
}

bool ImageDirectorySource::next(std::int64_t capture_ns) {
  if (position_ == images_.size()) return false;
  CameraFrame& frame = frames_.write_buffer();
  const cv::Mat image = cv::imread(images_[position_++].string(), cv::IMREAD_COLOR);  // BGR
  frame.wrong_size = image.empty() || image.cols != frame.width || image.rows != frame.height;
  if (image.empty()) ++unreadable_;
  if (!frame.wrong_size) {
    cv::Mat rgb(frame.height, frame.width, CV_8UC3, frame.pixels.data());  // writes into the frame's own buffer
    cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  }
  frame.capture_ns = capture_ns;
  frame.sequence = ++sequence_;
  frame.summarise();
  frames_.publish();
  return true;
}

}  // namespace lsre::hal
