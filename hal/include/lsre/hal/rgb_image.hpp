// read_rgb_image: an image file (a clip's cam/<view>/NNNNNN.png) decoded to
// 8-bit RGB exactly as ImageDirectorySource hands it to the tick. The tools
// that read clips off the vehicle (the evaluation, the training's frame cache,
// the VLM teacher) and the tests read frames through it: one decoder, so that
// what lsre eval scores is what lsred sees.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace lsre::hal {

/// Row-major RGB, three bytes per pixel, rows packed (width * 3 bytes each).
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
};

/// The image at `path` in RGB. Throws std::runtime_error "<path>: cannot read
/// the image" when it is missing or not an image OpenCV decodes.
[[nodiscard]] RgbImage read_rgb_image(const std::filesystem::path& path);

}  // namespace lsre::hal
