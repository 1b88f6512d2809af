// ViewResizer: agrees with OpenCV's INTER_AREA (the reference) to within one
// grey level, keeps a flat colour exactly, honours the row stride, and
// allocates nothing per frame.
#include "lsre/models/view_resizer.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "allocation_counter.hpp"

namespace lsre::models {
namespace {

cv::Mat random_image(int width, int height, std::uint32_t seed) {
  cv::Mat image(height, width, CV_8UC3);
  cv::RNG random(seed);
  random.fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(5, 5), 1.5);  // camera-like: neighbouring pixels correlate
  return image;
}

int worst_difference(const std::uint8_t* ours, const cv::Mat& reference) {
  int worst = 0;
  for (int i = 0; i < reference.rows * reference.cols * 3; ++i)
    worst = std::max(worst, std::abs(ours[i] - reference.data[i]));
  return worst;
}

TEST(ViewResizer, AgreesWithOpenCvInterArea) {
  for (const auto& [width, height] : {std::pair{384, 216}, {1920, 1080}, {640, 480}, {100, 70}}) {
    const cv::Mat source = random_image(width, height, static_cast<std::uint32_t>(width));
    ViewResizer resizer(width, height, 64);
    const std::uint8_t* ours = resizer.resize(source.data, source.step);
    cv::Mat reference;
    cv::resize(source, reference, cv::Size(64, 64), 0, 0, cv::INTER_AREA);
    EXPECT_LE(worst_difference(ours, reference), 1) << width << "x" << height;
  }
}

TEST(ViewResizer, KeepsAFlatColourExactlyAndHonoursTheStride) {
  cv::Mat wide(216, 400, CV_8UC3, cv::Scalar(10, 200, 77));
  const cv::Mat view = wide(cv::Rect(0, 0, 384, 216));  // a sub-image: rows are 400 pixels apart
  ViewResizer resizer(384, 216, 64);
  const std::uint8_t* out = resizer.resize(view.data, view.step);
  for (int i = 0; i < 64 * 64; ++i) {
    ASSERT_EQ(out[3 * i], 10);
    ASSERT_EQ(out[3 * i + 1], 200);
    ASSERT_EQ(out[3 * i + 2], 77);
  }
}

TEST(ViewResizer, ResizesWithoutAllocating) {
  const cv::Mat source = random_image(1920, 1080, 1);
  ViewResizer resizer(1920, 1080, 64);
  test::AllocationCounter counter;
  for (int i = 0; i < 10; ++i) ASSERT_NE(resizer.resize(source.data, source.step), nullptr);
  EXPECT_EQ(counter.allocations_on_this_thread(), 0U);
}

TEST(ViewResizer, RefusesNonPositiveSizes) { EXPECT_THROW(ViewResizer(0, 10, 64), std::invalid_argument); }

}  // namespace
}  // namespace lsre::models
