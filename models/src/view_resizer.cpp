// ViewResizer (see view_resizer.hpp).
#include "lsre/models/view_resizer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace lsre::models {

ViewResizer::AxisTable ViewResizer::make_table(int source, int target) {
  AxisTable table;
  const double scale = static_cast<double>(source) / target;  // source pixels per target pixel
  for (int i = 0; i < target; ++i) {
    const double begin = i * scale;
    const double end = (i + 1) * scale;
    const int first = static_cast<int>(std::floor(begin));
    const int last = std::min(source - 1, static_cast<int>(std::ceil(end)) - 1);
    table.first.push_back(first);
    table.count.push_back(last - first + 1);
    table.offset.push_back(table.weights.size());
    for (int s = first; s <= last; ++s) {
      const double overlap = std::min<double>(end, s + 1) - std::max<double>(begin, s);
      table.weights.push_back(static_cast<float>(overlap / scale));
    }
  }
  return table;
}

ViewResizer::ViewResizer(int source_width, int source_height, int target_side)
    : source_width_(source_width), source_height_(source_height), target_side_(target_side) {
  if (source_width <= 0 || source_height <= 0 || target_side <= 0) {
    throw std::invalid_argument("ViewResizer: sizes must be positive, got " + std::to_string(source_width) + "x" +
                                std::to_string(source_height) + " to " + std::to_string(target_side));
  }
  columns_ = make_table(source_width, target_side);
  rows_ = make_table(source_height, target_side);
  vertical_.resize(static_cast<std::size_t>(target_side) * source_width * 3);
  output_.resize(static_cast<std::size_t>(target_side) * target_side * 3);
}

const std::uint8_t* ViewResizer::resize(const std::uint8_t* pixels, std::size_t row_stride) noexcept {
  const int side = target_side_;
  const std::size_t row_values = static_cast<std::size_t>(source_width_) * 3;
  // Vertical first: whole source rows, weighted and summed along contiguous
  // memory, which vectorises (horizontal first was 4x slower: scattered bytes).
  for (int y = 0; y < side; ++y) {
    float* out = vertical_.data() + static_cast<std::size_t>(y) * row_values;
    std::fill(out, out + row_values, 0.0F);
    const float* weights = rows_.weights.data() + rows_.offset[y];
    for (int k = 0; k < rows_.count[y]; ++k) {
      const std::uint8_t* row = pixels + static_cast<std::size_t>(rows_.first[y] + k) * row_stride;
      const float weight = weights[k];
      for (std::size_t i = 0; i < row_values; ++i) out[i] += weight * static_cast<float>(row[i]);
    }
  }
  for (int y = 0; y < side; ++y) {
    const float* row = vertical_.data() + static_cast<std::size_t>(y) * row_values;
    std::uint8_t* out = output_.data() + static_cast<std::size_t>(y) * side * 3;
    for (int x = 0; x < side; ++x) {
      float sum[3] = {0.0F, 0.0F, 0.0F};
      const float* weights = columns_.weights.data() + columns_.offset[x];
      for (int k = 0; k < columns_.count[x]; ++k) {
        const float* pixel = row + static_cast<std::size_t>(columns_.first[x] + k) * 3;
        for (int c = 0; c < 3; ++c) sum[c] += weights[k] * pixel[c];
      }
      for (int c = 0; c < 3; ++c) out[x * 3 + c] = static_cast<std::uint8_t>(std::clamp(std::lround(sum[c]), 0L, 255L));
    }
  }
  return output_.data();
}

}  // namespace lsre::models
