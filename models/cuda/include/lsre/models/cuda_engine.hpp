// CudaEngine: the whole Monitor step on one GPU. Every device buffer (weights,
// activations, the latent state h and z) and the pinned host staging buffers
// are allocated when the model is loaded; the step itself (preprocess, conv
// encoder, transition, posterior, margin, the K-step rollout of the own plan
// and the counterfactual plans, batched) is captured once as a CUDA graph, so
// a tick is one upload, one graph launch and one small download. This header
// has no CUDA types: code that does not build with CUDA can still name it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "lsre/models/model_file.hpp"
#include "lsre/models/step_accelerator.hpp"

namespace lsre::models {

/// A CUDA or cuBLAS call that failed, with the call named: "cudaMalloc(weights): out of memory".
class CudaError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class CudaEngine final : public StepAccelerator {
 public:
  /// Uploads `model`; `batch` is 1 + the number of counterfactual plans (at
  /// most 9); the graph rolls out `horizon` steps. Throws CudaError when no
  /// device can be used or a call fails, std::invalid_argument on sizes.
  CudaEngine(const Model& model, int batch, int horizon);
  ~CudaEngine() override;
  CudaEngine(const CudaEngine&) = delete;
  CudaEngine& operator=(const CudaEngine&) = delete;

  void reset() noexcept override;
  /// One upload, one graph launch, one download. False (and `out`
  /// unspecified) when a CUDA call failed.
  bool step(const AcceleratedStepInput& in, AcceleratedStepOutput& out) noexcept override;
  [[nodiscard]] int batch() const noexcept override;
  [[nodiscard]] int horizon() const noexcept override;
  /// "cuda (NVIDIA H100 80GB HBM3)"
  [[nodiscard]] std::string_view name() const noexcept override;
  [[nodiscard]] std::string_view last_error() const noexcept override;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Empty when a CUDA device is usable; otherwise why not ("no CUDA device",
/// "no usable CUDA device (CUDA driver version is insufficient ...)").
[[nodiscard]] std::optional<std::string> cuda_device_problem();

}  // namespace lsre::models
