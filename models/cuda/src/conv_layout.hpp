// The CUDA engine's conv weight layout: torch stores [out][in][ky][kx]; the
// kernels read [out][(ky, kx, in)], the order of one channel-last patch, so
// that a patch's k adjacent pixels of one kernel row are adjacent in memory.
// (The CPU engine packs the transpose, [(ky, kx, in)][out], in channel_last_conv.)
#pragma once

namespace lsre::models {

/// torch's [out][in][ky][kx] -> [out][(ky, kx, in)].
inline void rearrange_conv_weight(const float* weight, int outputs, int channels, int kernel, float* out) noexcept {
  for (int o = 0; o < outputs; ++o) {
    for (int c = 0; c < channels; ++c) {
      for (int ky = 0; ky < kernel; ++ky) {
        for (int kx = 0; kx < kernel; ++kx) {
          out[(static_cast<long>(o) * kernel * kernel + ky * kernel + kx) * channels + c] =
              weight[((o * channels + c) * kernel + ky) * kernel + kx];
        }
      }
    }
  }
}

}  // namespace lsre::models
