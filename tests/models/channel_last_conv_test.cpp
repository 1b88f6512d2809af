// ChannelLastConv (an internal kernel of the CPU engine) against a plain
// six-loop convolution, over shapes that exercise every tile and block width:
// channel counts that are not whole vectors, one-pixel outputs, a kernel as
// large as its input, strides larger than the kernel, one to sixteen views.
// The input ends at a page that cannot be read and the output is followed by
// NaN canaries, so a read past the maps crashes and a write past them shows.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <random>
#include <vector>

#include "channel_last_conv.hpp"

namespace lsre::models {
namespace {

struct ConvShape {
  int views, in_side, in_channels, out_channels, kernel, stride;
};

/// `floats` values that end exactly where an unreadable page begins.
class GuardedInput {
 public:
  explicit GuardedInput(std::size_t floats) {
    page_ = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
    data_bytes_ = (floats * sizeof(float) + page_ - 1) / page_ * page_;
    mapping_ = mmap(nullptr, data_bytes_ + page_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    EXPECT_NE(mapping_, MAP_FAILED);
    mprotect(static_cast<char*>(mapping_) + data_bytes_, page_, PROT_NONE);
    values_ = reinterpret_cast<float*>(static_cast<char*>(mapping_) + data_bytes_) - floats;
  }
  ~GuardedInput() { munmap(mapping_, data_bytes_ + page_); }
  GuardedInput(const GuardedInput&) = delete;
  GuardedInput& operator=(const GuardedInput&) = delete;
  [[nodiscard]] float* data() const { return values_; }

 private:
  std::size_t page_ = 0;
  std::size_t data_bytes_ = 0;
  void* mapping_ = nullptr;
  float* values_ = nullptr;
};

/// The worst error of run_conv on `shape` relative to a double-precision
/// reference, and whether any canary after the output was overwritten.
struct ConvCheck {
  double worst_error = 0.0;
  bool canary_overwritten = false;
};

ConvCheck check_conv(const ConvShape& s, std::mt19937& random) {
  std::uniform_real_distribution<float> value(-1.0F, 1.0F);
  const int out_side = (s.in_side - s.kernel) / s.stride + 1;
  std::vector<float> weight(static_cast<std::size_t>(s.out_channels) * s.in_channels * s.kernel * s.kernel);
  std::vector<float> bias(static_cast<std::size_t>(s.out_channels));
  for (float& w : weight) w = value(random);
  for (float& b : bias) b = value(random);
  const std::size_t in_floats = static_cast<std::size_t>(s.views) * s.in_side * s.in_side * s.in_channels;
  GuardedInput in(in_floats);
  for (std::size_t i = 0; i < in_floats; ++i) in.data()[i] = value(random);

  std::vector<float> packed(packed_conv_floats(s.out_channels, s.in_channels, s.kernel));
  pack_conv(weight.data(), bias.data(), s.out_channels, s.in_channels, s.kernel, packed.data());
  constexpr std::size_t kCanaries = 64;
  const std::size_t out_floats = static_cast<std::size_t>(s.views) * out_side * out_side * s.out_channels;
  std::vector<float> out(out_floats + kCanaries, std::nanf(""));
  const ChannelLastConv conv{packed.data(), s.in_channels, s.out_channels, s.in_side, out_side, s.kernel, s.stride};
  run_conv(conv, in.data(), s.views, out.data());

  ConvCheck check;
  for (std::size_t i = out_floats; i < out.size(); ++i) check.canary_overwritten |= !std::isnan(out[i]);
  for (int v = 0; v < s.views; ++v) {
    for (int y = 0; y < out_side; ++y) {
      for (int x = 0; x < out_side; ++x) {
        for (int o = 0; o < s.out_channels; ++o) {
          double expected = bias[static_cast<std::size_t>(o)];
          for (int c = 0; c < s.in_channels; ++c) {
            for (int ky = 0; ky < s.kernel; ++ky) {
              for (int kx = 0; kx < s.kernel; ++kx) {
                const std::size_t w =
                    ((static_cast<std::size_t>(o) * s.in_channels + c) * s.kernel + ky) * s.kernel + kx;
                const std::size_t i =
                    ((static_cast<std::size_t>(v) * s.in_side + y * s.stride + ky) * s.in_side + x * s.stride + kx) *
                        s.in_channels +
                    c;
                expected += static_cast<double>(weight[w]) * in.data()[i];
              }
            }
          }
          const float actual = out[((static_cast<std::size_t>(v) * out_side + y) * out_side + x) * s.out_channels + o];
          const double error = std::isfinite(actual) ? std::fabs(actual - expected) / (1.0 + std::fabs(expected)) : 1e9;
          check.worst_error = std::max(check.worst_error, error);
        }
      }
    }
  }
  return check;
}

TEST(ChannelLastConv, MatchesAPlainConvolutionOnEveryTileShape) {
  std::mt19937 random(7);
  int shapes = 0;
  for (int out_channels : {1, 3, 7, 16, 17, 33, 64, 65, 128, 136, 256}) {
    for (int in_channels : {1, 3, 17}) {
      for (int views : {1, 4, 16}) {
        for (const auto& [side, kernel, stride] : {std::tuple{1, 1, 1}, std::tuple{4, 4, 2}, std::tuple{5, 2, 7},
                                                   std::tuple{9, 4, 2}, std::tuple{13, 3, 1}, std::tuple{6, 5, 1}}) {
          const ConvShape shape{views, side, in_channels, out_channels, kernel, stride};
          const ConvCheck check = check_conv(shape, random);
          ++shapes;
          ASSERT_LE(check.worst_error, 1e-4) << views << " views, side " << side << ", " << in_channels << " -> "
                                             << out_channels << " channels, kernel " << kernel << ", stride " << stride;
          ASSERT_FALSE(check.canary_overwritten)
              << "wrote past the output: " << out_channels << " channels, " << views << " views, side " << side;
        }
      }
    }
  }
  EXPECT_EQ(shapes, 11 * 3 * 3 * 6);
}

TEST(ChannelLastConv, MatchesOnTheReferenceModelsLayers) {
  std::mt19937 random(8);
  for (const ConvShape& shape : {ConvShape{4, 64, 3, 16, 4, 2}, ConvShape{4, 31, 16, 32, 4, 2},
                                 ConvShape{4, 14, 32, 64, 4, 2}, ConvShape{4, 6, 64, 128, 4, 2}}) {
    const ConvCheck check = check_conv(shape, random);
    EXPECT_LE(check.worst_error, 1e-4) << shape.in_channels << " -> " << shape.out_channels;
    EXPECT_FALSE(check.canary_overwritten);
  }
}

}  // namespace
}  // namespace lsre::models
