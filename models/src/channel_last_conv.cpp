// ChannelLastConv's kernel (see channel_last_conv.hpp). A tile is up to 8
// consecutive output positions (a row runs on into the next, and the last
// row of a view into the next view) times a block of weight vectors; its
// accumulators (at most kMaxAccumulators vectors) stay in registers for the
// whole patch. For each patch value the kernel loads the block's weight
// vectors once and one input value per position, so a tile of T positions
// and V vectors does T * V FMAs for T + V loads.
#include "channel_last_conv.hpp"

#include <algorithm>
#include <array>
#include <utility>

namespace lsre::models {
namespace {

constexpr int kMaxTile = 8;  // positions per tile

/// One tile: `valid` output positions whose patches start at `origins` in
/// `in`, vectors [first_vector, first_vector + Vectors) of the output
/// channels, written from `out` on. The origins past `valid` repeat the last
/// valid one (computed, not stored), so that no read leaves the maps.
template <int Positions, int Vectors>
void conv_tile(const ChannelLastConv& conv, const float* in, const long* origins, int valid, int first_vector,
               float* out) noexcept {
  const int run = conv.kernel * conv.in_channels;  // one kernel row: k adjacent pixels
  const long in_row = static_cast<long>(conv.in_side) * conv.in_channels;
  const int width = padded_channels(conv.out_channels);
  const float* weights = conv.packed + first_vector * kConvLanes;
  const float* bias = weights + static_cast<long>(conv.kernel) * run * width;

  const float* source[Positions];
  for (int p = 0; p < Positions; ++p) source[p] = in + origins[p];

  SimdFloats accumulators[Positions][Vectors];
  for (int v = 0; v < Vectors; ++v) {
    SimdFloats start;
    __builtin_memcpy(&start, bias + v * kConvLanes, sizeof(start));
    for (int p = 0; p < Positions; ++p) accumulators[p][v] = start;
  }
  for (int ky = 0; ky < conv.kernel; ++ky) {
    const long row = ky * in_row;
    const float* weight_row = weights + static_cast<long>(ky) * run * width;
    for (int r = 0; r < run; ++r) {
      SimdFloats w[Vectors];
      for (int v = 0; v < Vectors; ++v) {
        __builtin_memcpy(&w[v], weight_row + static_cast<long>(r) * width + v * kConvLanes, sizeof(w[v]));
      }
      for (int p = 0; p < Positions; ++p) {
        const float value = source[p][row + r];
        for (int v = 0; v < Vectors; ++v) accumulators[p][v] += value * w[v];
      }
    }
  }

  const int channels_left = conv.out_channels - first_vector * kConvLanes;
  for (int p = 0; p < valid; ++p) {
    float* target = out + static_cast<long>(p) * conv.out_channels + first_vector * kConvLanes;
    for (int v = 0; v < Vectors; ++v) {
      const int count = std::min(kConvLanes, channels_left - v * kConvLanes);
      if (count <= 0) break;
      __builtin_memcpy(target + v * kConvLanes, &accumulators[p][v], sizeof(float) * count);
    }
  }
}

using TileKernel = void (*)(const ChannelLastConv&, const float*, const long*, int, int, float*) noexcept;

template <int Vectors, std::size_t... Index>
constexpr std::array<TileKernel, kMaxTile> kernels_of_width(std::index_sequence<Index...>) {
  return {((Index + 1) * Vectors <= kMaxAccumulators ? &conv_tile<Index + 1, Vectors> : nullptr)...};
}

/// kernels[log2(Vectors)][Positions - 1]; null where the accumulators would not fit.
constexpr std::array<std::array<TileKernel, kMaxTile>, 4> kKernels = {
    kernels_of_width<1>(std::make_index_sequence<kMaxTile>{}),
    kernels_of_width<2>(std::make_index_sequence<kMaxTile>{}),
    kernels_of_width<4>(std::make_index_sequence<kMaxTile>{}),
    kernels_of_width<8>(std::make_index_sequence<kMaxTile>{})};

struct TilePlan {
  int vectors_log2 = 0;
  int positions = 1;
};

/// The tile with the most accumulators the registers hold (most FMAs per
/// load); of two as large, the one with more positions, which reads the
/// weights fewer times. Then the positions are split into tiles of equal
/// size, so that as few as possible repeat.
TilePlan plan_tiles(const ChannelLastConv& conv, int positions) noexcept {
  const int vector_count = padded_channels(conv.out_channels) / kConvLanes;
  TilePlan best;
  int best_work = 0;
  for (int log2 = 0; log2 <= 3; ++log2) {
    const int vectors = 1 << log2;
    if (vector_count % vectors != 0) continue;
    const int tile = std::min({positions, kMaxTile, kMaxAccumulators / vectors});
    if (tile * vectors > best_work) {
      best_work = tile * vectors;
      best = {log2, tile};
    }
  }
  const int tiles = (positions + best.positions - 1) / best.positions;
  best.positions = (positions + tiles - 1) / tiles;
  return best;
}

}  // namespace

void pack_conv(const float* weight, const float* bias, int out_channels, int in_channels, int kernel,
               float* packed) noexcept {
  const long width = padded_channels(out_channels);
  const long patch = static_cast<long>(kernel) * kernel * in_channels;
  std::fill(packed, packed + packed_conv_floats(out_channels, in_channels, kernel), 0.0F);
  const float* source = weight;  // torch's order: [out][in][ky][kx]
  for (int o = 0; o < out_channels; ++o) {
    for (int c = 0; c < in_channels; ++c) {
      for (int ky = 0; ky < kernel; ++ky) {
        for (int kx = 0; kx < kernel; ++kx) {
          const long patch_index = (static_cast<long>(ky) * kernel + kx) * in_channels + c;
          packed[patch_index * width + o] = *source++;
        }
      }
    }
    packed[patch * width + o] = bias[o];
  }
}

void run_conv(const ChannelLastConv& conv, const float* in, int views, float* out) noexcept {
  const int positions = views * conv.out_side * conv.out_side;
  const TilePlan plan = plan_tiles(conv, positions);
  const TileKernel kernel = kKernels[static_cast<std::size_t>(plan.vectors_log2)][plan.positions - 1];
  const int vectors = 1 << plan.vectors_log2;
  const int vector_count = padded_channels(conv.out_channels) / kConvLanes;
  const long in_row = static_cast<long>(conv.in_side) * conv.in_channels;
  const long in_view = in_row * conv.in_side;
  for (int first_vector = 0; first_vector < vector_count; first_vector += vectors) {
    int view = 0;  // the next position's place, stepped along (no divisions per tile)
    int y = 0;
    int x = 0;
    for (int first = 0; first < positions; first += plan.positions) {
      const int valid = std::min(plan.positions, positions - first);
      long origins[kMaxTile];
      for (int p = 0; p < plan.positions; ++p) {
        if (p >= valid) {
          origins[p] = origins[valid - 1];
          continue;
        }
        origins[p] = view * in_view + static_cast<long>(y) * conv.stride * in_row +
                     static_cast<long>(x) * conv.stride * conv.in_channels;
        if (++x == conv.out_side) {
          x = 0;
          if (++y == conv.out_side) {
            y = 0;
            ++view;
          }
        }
      }
      kernel(conv, in, origins, valid, first_vector, out + static_cast<long>(first) * conv.out_channels);
    }
  }
}

}  // namespace lsre::models
