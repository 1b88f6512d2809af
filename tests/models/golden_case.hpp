// The golden parity case: a small model and fixed inputs whose libtorch
// outputs are committed in tests/models/golden/, so a build without libtorch
// still checks the CPU engine against libtorch's numbers. make_golden.cpp
// writes the files (with libtorch); golden_parity_test.cpp checks them.
#pragma once

#include "lsre/models/model_file.hpp"

namespace lsre::test {

/// Small enough that the committed files stay a few hundred KiB.
inline models::ModelArchitecture golden_architecture() {
  models::ModelArchitecture a;
  a.channels = {8, 8, 8, 8};
  a.embed = 32;
  a.deter = 32;
  a.stoch = 8;
  a.hidden = 16;
  a.classifier_hidden = {16, 16};
  return a;
}

inline constexpr int kGoldenBatch = 3;
inline constexpr int kGoldenHorizon = 50;
inline constexpr const char* kGoldenModelFile = "golden_model.safetensors";
inline constexpr const char* kGoldenTensorsFile = "golden_tensors.safetensors";

}  // namespace lsre::test
