// PackedLinear's kernels (see packed_linear.hpp). GCC/Clang vector types of one
// SIMD register, so the accumulator tile stays in registers on any SIMD: for
// each input k, one panel row of weights is loaded once and multiplied into
// every column's accumulators. Enough independent accumulators (8 or more
// vector chains) hide the FMA latency, and two panels per pass halve the
// loads of x per FMA: batch 1 runs four panels at once, batches 2-6 two,
// larger batches one (measured: batch 4 in 28 us instead of 40 for 768x384).
// At most 12 accumulators, which AVX2's 16 registers also hold.
#include "packed_linear.hpp"

#include <algorithm>

namespace lsre::models {
namespace {

static_assert(9 <= kMaxAccumulators && 2 * 6 <= kMaxAccumulators, "apply_packed's tiles must fit the registers");

template <int Batch, int Panels>
void panel_kernel(const PackedLinear& layer, const float* x, float* y, int first_panel) noexcept {
  SimdFloats accumulators[Panels][Batch] = {};
  const int inputs = layer.inputs;
  const float* panels[Panels];
  for (int p = 0; p < Panels; ++p) panels[p] = layer.panels + static_cast<long>(first_panel + p) * inputs * kPanelRows;
  for (int k = 0; k < inputs; ++k) {
    for (int p = 0; p < Panels; ++p) {
      SimdFloats weights;
      __builtin_memcpy(&weights, panels[p] + static_cast<long>(k) * kPanelRows, sizeof(weights));
      for (int b = 0; b < Batch; ++b) accumulators[p][b] += x[static_cast<long>(b) * inputs + k] * weights;
    }
  }
  for (int p = 0; p < Panels; ++p) {
    const int row0 = (first_panel + p) * kPanelRows;
    const int rows = std::min(kPanelRows, layer.outputs - row0);
    for (int b = 0; b < Batch; ++b) {
      float* out = y + static_cast<long>(b) * layer.outputs + row0;
      for (int j = 0; j < rows; ++j) out[j] = accumulators[p][b][j] + (layer.bias ? layer.bias[row0 + j] : 0.0F);
    }
  }
}

template <int Batch, int Panels>
void run_panels(const PackedLinear& layer, const float* x, float* y) noexcept {
  int panel = 0;
  for (; panel + Panels <= layer.panel_count; panel += Panels) panel_kernel<Batch, Panels>(layer, x, y, panel);
  for (; panel < layer.panel_count; ++panel) panel_kernel<Batch, 1>(layer, x, y, panel);
}

}  // namespace

void pack_weight(const float* weight, int outputs, int inputs, float* panels) noexcept {
  const int panel_count = (outputs + kPanelRows - 1) / kPanelRows;
  for (int panel = 0; panel < panel_count; ++panel) {
    for (int k = 0; k < inputs; ++k) {
      for (int j = 0; j < kPanelRows; ++j) {
        const int row = panel * kPanelRows + j;
        panels[(static_cast<long>(panel) * inputs + k) * kPanelRows + j] =
            row < outputs ? weight[static_cast<long>(row) * inputs + k] : 0.0F;
      }
    }
  }
}

void apply_packed(const PackedLinear& layer, const float* x, float* y, int batch) noexcept {
  switch (batch) {
    case 1:
      return run_panels<1, 4>(layer, x, y);
    case 2:
      return run_panels<2, 2>(layer, x, y);
    case 3:
      return run_panels<3, 2>(layer, x, y);
    case 4:
      return run_panels<4, 2>(layer, x, y);
    case 5:
      return run_panels<5, 2>(layer, x, y);
    case 6:
      return run_panels<6, 2>(layer, x, y);
    case 7:
      return run_panels<7, 1>(layer, x, y);
    case 8:
      return run_panels<8, 1>(layer, x, y);
    default:  // the engine refuses a max_batch above kMaxPackedBatch
      return run_panels<kMaxPackedBatch, 1>(layer, x, y);
  }
}

}  // namespace lsre::models
