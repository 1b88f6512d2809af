// ViewResizer: brings a camera image of another size to the model's square
// input (area averaging, separable: OpenCV's INTER_AREA when shrinking; when
// enlarging it takes the covering source pixel where OpenCV interpolates), with every table
// and buffer made in the constructor. cv::resize allocates two buffers per
// call (measured), which the 100 ms path may not; this does not.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lsre::models {

class ViewResizer {
 public:
  /// For RGB images of source_width x source_height, to target_side x target_side.
  /// The aspect ratio is not kept: the model was trained on views resized the same way.
  ViewResizer(int source_width, int source_height, int target_side);

  /// Resizes `pixels` (rows of interleaved RGB, `row_stride` bytes apart) and
  /// returns the target image, valid until the next call.
  const std::uint8_t* resize(const std::uint8_t* pixels, std::size_t row_stride) noexcept;

  [[nodiscard]] int source_width() const noexcept { return source_width_; }
  [[nodiscard]] int source_height() const noexcept { return source_height_; }
  [[nodiscard]] int target_side() const noexcept { return target_side_; }

 private:
  /// For one axis: output i averages source[first[i] .. first[i] + count[i]) with weights.
  struct AxisTable {
    std::vector<int> first, count;
    std::vector<float> weights;       ///< concatenated, count[i] per output
    std::vector<std::size_t> offset;  ///< where output i's weights start
  };
  static AxisTable make_table(int source, int target);

  int source_width_, source_height_, target_side_;
  AxisTable columns_, rows_;
  std::vector<float> vertical_;  ///< [target row][source column][3]
  std::vector<std::uint8_t> output_;
};

}  // namespace lsre::models
