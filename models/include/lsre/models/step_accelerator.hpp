// StepAccelerator: an engine that runs Monitor's whole model step elsewhere
// (the CUDA engine, models/cuda/) behind one call. Monitor keeps what is not
// the model's arithmetic: input checks, normalisation, resizing, the rollout's
// actions, hysteresis and the fault rules, so that both engines report alike.
// The interface has no CUDA types, so models/ does not depend on CUDA.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

namespace lsre::models {

/// A tick's inputs, normalised as CpuEngine normalises them.
struct AcceleratedStepInput {
  std::span<const std::uint8_t* const> views;  ///< image_size^2 RGB rows per view, model view order
  const float* ego = nullptr;                  ///< ego_dim
  const float* action = nullptr;               ///< action_dim: the action applied since the last step
  /// horizon x batch x action_dim: every rollout column's action at every step
  /// (column 0 the own plan, then the counterfactual plans in order).
  const float* rollout_actions = nullptr;
};

struct AcceleratedStepOutput {
  float margin = 0.0F;  ///< g_t
  float value = 0.0F;   ///< V_t of the own plan over the full horizon
  std::array<float, 8> counterfactual_values{};
  bool state_finite = false;  ///< h and z after the step hold no NaN or Inf
  float device_ms = 0.0F;     ///< the step's time on the device
};

class StepAccelerator {
 public:
  virtual ~StepAccelerator() = default;
  /// Zero latent state.
  virtual void reset() noexcept = 0;
  /// One tick; false when the device failed (Monitor reports a model fault).
  virtual bool step(const AcceleratedStepInput& in, AcceleratedStepOutput& out) noexcept = 0;
  /// 1 + the number of counterfactual plans it was built for.
  [[nodiscard]] virtual int batch() const noexcept = 0;
  [[nodiscard]] virtual int horizon() const noexcept = 0;
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  /// What made the last failed step fail ("cudaGraphLaunch: an illegal memory access ..."); empty when none did.
  [[nodiscard]] virtual std::string_view last_error() const noexcept = 0;
};

}  // namespace lsre::models
