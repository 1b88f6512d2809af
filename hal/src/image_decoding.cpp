// decode_image_file, conversion_to_rgb and read_rgb_image (see image_decoding.hpp, rgb_image.hpp).
#include "image_decoding.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "lsre/hal/rgb_image.hpp"

namespace lsre::hal {

cv::Mat decode_image_file(const std::filesystem::path& path) { return cv::imread(path.string(), cv::IMREAD_COLOR); }

int conversion_to_rgb(const cv::Mat& image) noexcept {
  if (image.depth() != CV_8U) return -1;
  switch (image.channels()) {
    case 1:
      return cv::COLOR_GRAY2RGB;
    case 3:
      return cv::COLOR_BGR2RGB;
    case 4:
      return cv::COLOR_BGRA2RGB;
    default:
      return -1;
  }
}

RgbImage read_rgb_image(const std::filesystem::path& path) {
  const cv::Mat decoded = decode_image_file(path);
  const int conversion = decoded.empty() ? -1 : conversion_to_rgb(decoded);
  if (conversion < 0) throw std::runtime_error(path.string() + ": cannot read the image");
  RgbImage image;
  image.width = decoded.cols;
  image.height = decoded.rows;
  image.pixels.resize(static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3);
  cv::Mat rgb(image.height, image.width, CV_8UC3, image.pixels.data());  // converts into the image's own buffer
  cv::cvtColor(decoded, rgb, conversion);
  return image;
}

}  // namespace lsre::hal
