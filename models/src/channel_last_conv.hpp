// ChannelLastConv: a convolution over channel-last maps [view][row][column][channel]
// computed directly, with no im2col matrix: a tile of up to 8 output positions
// reads its patches in place, each weight vector (kSimdLanes output channels)
// is loaded once per tile, and each input value once per block of output
// channels. The im2col version copied every input value k² / stride² times
// (4x), and Eigen's GEMM then copied that matrix again into its packed form;
// the direct kernel takes the encoder from 0.82 to 0.56 ms. Internal to the
// CPU engine.
#pragma once

#include <cstddef>

#include "simd_floats.hpp"

namespace lsre::models {

inline constexpr int kConvLanes = kSimdLanes;  ///< output channels per weight vector

struct ChannelLastConv {
  const float* packed =
      nullptr;  ///< pack_conv() output: [(ky, kx, in)][out, padded to kConvLanes], then the bias [padded]
  int in_channels = 0;
  int out_channels = 0;
  int in_side = 0;
  int out_side = 0;
  int kernel = 0;
  int stride = 0;
};

/// Output channels rounded up to whole weight vectors.
inline int padded_channels(int out_channels) { return (out_channels + kConvLanes - 1) / kConvLanes * kConvLanes; }

/// Floats pack_conv() writes for a conv of these sizes.
inline std::size_t packed_conv_floats(int out_channels, int in_channels, int kernel) {
  return (static_cast<std::size_t>(kernel) * kernel * in_channels + 1) *
         static_cast<std::size_t>(padded_channels(out_channels));
}

/// Writes torch's weight [out][in][ky][kx] and bias [out] into `packed`
/// (packed_conv_floats() floats); channels past `out_channels` are 0.
void pack_conv(const float* weight, const float* bias, int out_channels, int in_channels, int kernel,
               float* packed) noexcept;

/// out [view][row][column][out channel] = bias + W * in, over `views` maps of
/// in_side² positions (valid padding), no activation.
void run_conv(const ChannelLastConv& conv, const float* in, int views, float* out) noexcept;

}  // namespace lsre::models
