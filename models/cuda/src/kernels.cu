// The CUDA engine's kernels (see kernels.cuh).
#include "kernels.cuh"

namespace lsre::models::cuda {
namespace {

constexpr int kThreads = 256;

int blocks_for(int count) { return (count + kThreads - 1) / kThreads; }

// The CPU engine's ELU, max(x, 0) + exp(min(x, 0)) - 1, so both round alike.
__device__ float elu(float x) { return fmaxf(x, 0.0F) + (expf(fminf(x, 0.0F)) - 1.0F); }

__device__ float logistic(float x) { return 1.0F / (1.0F + expf(-x)); }

__global__ void normalise_views(const std::uint8_t* pixels, float* image, int count) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < count) image[i] = static_cast<float>(pixels[i]) * (1.0F / 255.0F) - 0.5F;
}

__global__ void conv_elu(ConvShape s, const float* weight, const float* bias, const float* in, float* out) {
  const int total = s.views * s.out_side * s.out_side * s.out_channels;
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= total) return;
  // Consecutive threads write consecutive channels of one output pixel.
  const int o = i % s.out_channels;
  const int pixel = i / s.out_channels;
  const int x = pixel % s.out_side;
  const int y = (pixel / s.out_side) % s.out_side;
  const int view = pixel / (s.out_side * s.out_side);
  const float* patch = in + ((static_cast<long>(view) * s.in_side + y * s.stride) * s.in_side + x * s.stride) *
                                s.in_channels;
  const float* w = weight + static_cast<long>(o) * s.kernel * s.kernel * s.in_channels;
  float sum = bias[o];
  for (int ky = 0; ky < s.kernel; ++ky) {
    const float* row = patch + static_cast<long>(ky) * s.in_side * s.in_channels;
    for (int j = 0; j < s.kernel * s.in_channels; ++j) sum += *w++ * row[j];
  }
  out[i] = elu(sum);
}

__global__ void flatten_maps(const float* maps, int views, int channels, int side, const float* ego, int ego_dim,
                             float* out) {
  const int plane = side * side;
  const int features = views * channels * plane;
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < features) {
    const int pixel = i % plane;
    const int channel = (i / plane) % channels;
    const int view = i / (plane * channels);
    out[i] = maps[(static_cast<long>(view) * plane + pixel) * channels + channel];
  } else if (i < features + ego_dim) {
    out[i] = ego[i - features];
  }
}

__global__ void linear(const float* weight, const float* bias, const float* x, float* y, int outputs, int inputs,
                       int batch, bool apply_elu) {
  const int warp = (blockIdx.x * blockDim.x + threadIdx.x) / 32;
  const int lane = threadIdx.x % 32;
  if (warp >= outputs * batch) return;
  const int o = warp % outputs;
  const int column = warp / outputs;
  const float* w = weight + static_cast<long>(o) * inputs;
  const float* in = x + static_cast<long>(column) * inputs;
  float sum = 0.0F;
  for (int i = lane; i < inputs; i += 32) sum += w[i] * in[i];
  for (int offset = 16; offset > 0; offset /= 2) sum += __shfl_down_sync(0xFFFFFFFFU, sum, offset);
  if (lane == 0) {
    if (bias != nullptr) sum += bias[o];
    y[static_cast<long>(column) * outputs + o] = apply_elu ? elu(sum) : sum;
  }
}

__global__ void concatenate(const float* a, int a_rows, const float* b, int b_rows, float* out, int batch) {
  const int rows = a_rows + b_rows;
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= rows * batch) return;
  const int row = i % rows;
  const int column = i / rows;
  out[i] = row < a_rows ? a[column * a_rows + row] : b[column * b_rows + row - a_rows];
}

// One block per column; kThreads threads share the 3 deter values of the LayerNorm.
__global__ void gru_gates(const float* gates, const float* norm_weight, const float* norm_bias, const float* h,
                          float* h_out, int deter) {
  __shared__ float partial[kThreads];
  const int column = blockIdx.x;
  const float* g = gates + static_cast<long>(column) * 3 * deter;
  const int count = 3 * deter;
  float sum = 0.0F;
  for (int i = threadIdx.x; i < count; i += blockDim.x) sum += g[i];
  partial[threadIdx.x] = sum;
  __syncthreads();
  for (int stride = blockDim.x / 2; stride > 0; stride /= 2) {
    if (threadIdx.x < stride) partial[threadIdx.x] += partial[threadIdx.x + stride];
    __syncthreads();
  }
  const float mean = partial[0] / count;
  __syncthreads();
  float squares = 0.0F;
  for (int i = threadIdx.x; i < count; i += blockDim.x) squares += (g[i] - mean) * (g[i] - mean);
  partial[threadIdx.x] = squares;
  __syncthreads();
  for (int stride = blockDim.x / 2; stride > 0; stride /= 2) {
    if (threadIdx.x < stride) partial[threadIdx.x] += partial[threadIdx.x + stride];
    __syncthreads();
  }
  const float scale = rsqrtf(partial[0] / count + 1e-5F);  // torch::nn::LayerNorm's epsilon
  const auto normalised = [&](int i) { return (g[i] - mean) * scale * norm_weight[i] + norm_bias[i]; };
  for (int i = threadIdx.x; i < deter; i += blockDim.x) {
    const float reset = logistic(normalised(i));
    const float candidate = tanhf(reset * normalised(deter + i));
    const float update = logistic(normalised(2 * deter + i) - 1.0F);
    const long at = static_cast<long>(column) * deter + i;
    h_out[at] = update * candidate + (1.0F - update) * h[at];
  }
}

__global__ void gaussian_mean(const float* head, float* z, int stoch, int batch) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < stoch * batch) z[i] = head[(i / stoch) * 2 * stoch + i % stoch];
}

__global__ void broadcast_column(const float* source, int rows, float* out, int batch) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < rows * batch) out[i] = source[i % rows];
}

__global__ void accumulate(const float* margins, float* sums, float weight, bool first, int batch) {
  const int i = threadIdx.x;
  if (i < batch) sums[i] = first ? margins[i] : sums[i] + weight * margins[i];
}

__global__ void scale_values(const float* sums, float* values, float scale, int batch) {
  const int i = threadIdx.x;
  if (i < batch) values[i] = sums[i] * scale;
}

__global__ void all_finite(const float* a, int a_count, const float* b, int b_count, int* finite) {
  __shared__ int ok;
  if (threadIdx.x == 0) ok = 1;
  __syncthreads();
  for (int i = threadIdx.x; i < a_count + b_count; i += blockDim.x) {
    const float value = i < a_count ? a[i] : b[i - a_count];
    if (!isfinite(value)) ok = 0;
  }
  __syncthreads();
  if (threadIdx.x == 0) *finite = ok;
}

}  // namespace

void launch_normalise_views(const std::uint8_t* pixels, float* image, int count, cudaStream_t stream) {
  normalise_views<<<blocks_for(count), kThreads, 0, stream>>>(pixels, image, count);
}

void launch_conv_elu(const ConvShape& shape, const float* weight, const float* bias, const float* in, float* out,
                     cudaStream_t stream) {
  const int total = shape.views * shape.out_side * shape.out_side * shape.out_channels;
  conv_elu<<<blocks_for(total), kThreads, 0, stream>>>(shape, weight, bias, in, out);
}

void launch_flatten_maps(const float* maps, int views, int channels, int side, const float* ego, int ego_dim,
                         float* out, cudaStream_t stream) {
  const int total = views * channels * side * side + ego_dim;
  flatten_maps<<<blocks_for(total), kThreads, 0, stream>>>(maps, views, channels, side, ego, ego_dim, out);
}

void launch_linear(const float* weight, const float* bias, const float* x, float* y, int outputs, int inputs,
                   int batch, bool elu, cudaStream_t stream) {
  const int threads = outputs * batch * 32;
  linear<<<blocks_for(threads), kThreads, 0, stream>>>(weight, bias, x, y, outputs, inputs, batch, elu);
}

void launch_concatenate(const float* a, int a_rows, const float* b, int b_rows, float* out, int batch,
                        cudaStream_t stream) {
  concatenate<<<blocks_for((a_rows + b_rows) * batch), kThreads, 0, stream>>>(a, a_rows, b, b_rows, out, batch);
}

void launch_gru_gates(const float* gates, const float* norm_weight, const float* norm_bias, const float* h,
                      float* h_out, int deter, int batch, cudaStream_t stream) {
  gru_gates<<<batch, kThreads, 0, stream>>>(gates, norm_weight, norm_bias, h, h_out, deter);
}

void launch_gaussian_mean(const float* head, float* z, int stoch, int batch, cudaStream_t stream) {
  gaussian_mean<<<blocks_for(stoch * batch), kThreads, 0, stream>>>(head, z, stoch, batch);
}

void launch_broadcast_column(const float* source, int rows, float* out, int batch, cudaStream_t stream) {
  broadcast_column<<<blocks_for(rows * batch), kThreads, 0, stream>>>(source, rows, out, batch);
}

void launch_accumulate(const float* margins, float* sums, float weight, bool first, int batch, cudaStream_t stream) {
  accumulate<<<1, 32, 0, stream>>>(margins, sums, weight, first, batch);
}

void launch_scale(const float* sums, float* values, float scale, int batch, cudaStream_t stream) {
  scale_values<<<1, 32, 0, stream>>>(sums, values, scale, batch);
}

void launch_all_finite(const float* a, int a_count, const float* b, int b_count, int* finite, cudaStream_t stream) {
  all_finite<<<1, kThreads, 0, stream>>>(a, a_count, b, b_count, finite);
}

}  // namespace lsre::models::cuda
