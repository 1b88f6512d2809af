// The decoding every image file of a clip goes through, whether the replay
// camera publishes it to the tick (ImageDirectorySource) or a tool reads it
// (read_rgb_image), and the conversion of a decoded image to RGB that the live
// camera shares. Private to hal/.
#pragma once

#include <filesystem>
#include <opencv2/core/mat.hpp>

namespace lsre::hal {

/// The file as OpenCV decodes it (8-bit BGR); empty when it cannot be read.
[[nodiscard]] cv::Mat decode_image_file(const std::filesystem::path& path);

/// The cv::cvtColor code that turns `image` (grey, BGR or BGRA, 8-bit) into
/// RGB; -1 for any other pixel format.
[[nodiscard]] int conversion_to_rgb(const cv::Mat& image) noexcept;

}  // namespace lsre::hal
