// PackedLinear: a dense layer's weights repacked when the model is loaded into
// panels of kPanelRows output rows (one SIMD register: 16 on AVX-512, 8 on
// AVX2, 4 on NEON), laid out [panel][input][kPanelRows]. One pass over the
// panels serves every column of a small batch (the rollout's own plan plus its
// counterfactual plans), so a batch of 4 costs about twice one column instead
// of four times, and each load feeds as many FMAs as there are columns.
// Internal to the CPU engine.
#pragma once

#include "simd_floats.hpp"

namespace lsre::models {

inline constexpr int kPanelRows = kSimdLanes;
inline constexpr int kMaxPackedBatch = 9;  ///< the widest batch apply_packed has a kernel for

struct PackedLinear {
  const float* panels = nullptr;  ///< [panel_count][inputs][kPanelRows], rows past `outputs` are 0
  const float* bias = nullptr;    ///< [outputs] or null
  int outputs = 0;
  int inputs = 0;
  int panel_count = 0;
};

/// Floats the packed form of an outputs x inputs weight needs.
inline int packed_floats(int outputs, int inputs) {
  return (outputs + kPanelRows - 1) / kPanelRows * kPanelRows * inputs;
}

/// Writes row-major `weight` [outputs][inputs] into `panels` (packed_floats() floats).
void pack_weight(const float* weight, int outputs, int inputs, float* panels) noexcept;

/// y (column-major [outputs][batch]) = W x + b for x column-major [inputs][batch], 1 <= batch <= 9.
void apply_packed(const PackedLinear& layer, const float* x, float* y, int batch) noexcept;

}  // namespace lsre::models
