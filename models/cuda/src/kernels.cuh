// The CUDA engine's kernels, one per layer kind, written for batch 1 to 9:
// plain loops over plain arrays in the CPU engine's layouts (channel-last
// conv maps, column-major [size][batch] vectors), so that both engines read
// the same rearranged weights and their results can be compared element by
// element. Private to models/cuda.
#pragma once

#include <cuda_runtime.h>

#include <cstdint>

namespace lsre::models::cuda {

/// uint8 RGB [view][row][column][3] -> float in [-0.5, 0.5], same layout.
void launch_normalise_views(const std::uint8_t* pixels, float* image, int count, cudaStream_t stream);

/// out[view][y][x][o] = ELU(bias[o] + sum W[o][(ky, kx, c)] in[view][y s + ky][x s + kx][c]).
struct ConvShape {
  int views, in_channels, out_channels, in_side, out_side, kernel, stride;
};
void launch_conv_elu(const ConvShape& shape, const float* weight, const float* bias, const float* in, float* out,
                     cudaStream_t stream);

/// [view][y][x][channel] -> [view][channel][y][x] (torch's flatten order), then `ego` appended.
void launch_flatten_maps(const float* maps, int views, int channels, int side, const float* ego, int ego_dim,
                         float* out, cudaStream_t stream);

/// y[column][o] = bias[o] + sum_i W[o][i] x[column][i], ELU applied when `elu`.
/// One warp per output value; W row-major [outputs][inputs].
void launch_linear(const float* weight, const float* bias, const float* x, float* y, int outputs, int inputs,
                   int batch, bool elu, cudaStream_t stream);

/// out[column] = [a[column] (a_rows), b[column] (b_rows)].
void launch_concatenate(const float* a, int a_rows, const float* b, int b_rows, float* out, int batch,
                        cudaStream_t stream);

/// Per column: LayerNorm over the 3 deter gate values, then Dreamer's GRU
/// gates (reset, candidate, update - 1) into h_out. One block per column.
void launch_gru_gates(const float* gates, const float* norm_weight, const float* norm_bias, const float* h,
                      float* h_out, int deter, int batch, cudaStream_t stream);

/// Copies the means (the first stoch of each column's 2 stoch head outputs) into z.
void launch_gaussian_mean(const float* head, float* z, int stoch, int batch, cudaStream_t stream);

/// Copies one column (h, z) into every one of `batch` columns.
void launch_broadcast_column(const float* source, int rows, float* out, int batch, cudaStream_t stream);

/// sums[column] = (first ? margins[column] : sums[column] + weight margins[column]).
void launch_accumulate(const float* margins, float* sums, float weight, bool first, int batch, cudaStream_t stream);

/// values[column] = sums[column] * scale.
void launch_scale(const float* sums, float* values, float scale, int batch, cudaStream_t stream);

/// finite[0] = 1 when every value of a and b is finite, else 0.
void launch_all_finite(const float* a, int a_count, const float* b, int b_count, int* finite, cudaStream_t stream);

}  // namespace lsre::models::cuda
