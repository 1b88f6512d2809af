// Monitor: the one piece of code that turns an observation into a risk report
// (docs/architecture.md section 1). It owns the engine and everything that persists
// between ticks (latent state h and z, hysteresis state); lsred drives it from
// its 100 ms task and lsre eval from a log, with identical results for the
// same inputs. step() allocates nothing, locks nothing, throws nothing and
// never reports SAFE when an input or the model's output is not finite.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "lsre/models/cpu_engine.hpp"
#include "lsre/models/hysteresis.hpp"
#include "lsre/models/rollout.hpp"
#include "lsre/models/step_accelerator.hpp"
#include "lsre/models/view_resizer.hpp"

namespace lsre::models {

enum class RiskState : std::uint8_t { safe = 0, caution = 1, unsafe = 2, fault = 3 };

/// Why a report is FAULT (bits of RiskReport::faults).
enum MonitorFault : std::uint32_t {
  kFaultInputNotFinite = 1U << 0,  ///< ego state or action holds NaN or Inf
  kFaultMissingView = 1U << 1,     ///< fewer views than the model has, or a null one
  kFaultModelNotFinite = 1U << 2,  ///< the model produced NaN or Inf (latent state reset)
  kFaultPlanInvalid = 1U << 3,     ///< planned_actions given but not horizon x action_dim finite values
};

struct Observation {
  std::span<const std::uint8_t* const>
      views;                               ///< model view order, RGB rows; image_size^2 or MonitorConfig::camera_sizes
  std::span<const float> ego;              ///< raw ego state (ego_dim)
  std::span<const float> action;           ///< the action applied since the last step (action_dim); held in the rollout
  std::span<const float> planned_actions;  ///< optional: exactly horizon x action_dim raw actions for the own rollout
  std::int64_t rollout_deadline_ns = 0;    ///< CLOCK_MONOTONIC; 0: roll out the full horizon
};

struct StageTimings {
  std::int64_t encode_ns = 0;
  std::int64_t filter_ns = 0;  ///< transition, posterior and margin
  std::int64_t rollout_ns = 0;
  std::int64_t total_ns = 0;
};

inline constexpr std::size_t kMaxCounterfactualPlans = 8;

struct RiskReport {
  std::uint64_t sequence = 0;  ///< steps since construction or reset()
  float margin = 0.0F;         ///< g_t of the risk state (the state classifier's where the model has one)
  float value = 0.0F;          ///< V_t
  float state_signal = 0.0F;   ///< what the risk state's hysteresis watched: g_t averaged over the state window
  float risk = 1.0F;           ///< in [0, 1]: 0 at state_signal >= margin delta, 1 at <= -delta
  RiskState state = RiskState::fault;
  bool unsafe = true;        ///< the risk state: unsafe now (the state band's hysteresis on state_signal)
  bool warning = true;       ///< the early warning: unsafe within the horizon (the warning band's hysteresis on V_t)
  std::uint32_t faults = 0;  ///< MonitorFault bits
  int steps = 0;             ///< rollout steps taken
  bool rollout_cut_short = false;
  std::uint32_t counterfactual_count = 0;
  std::array<float, kMaxCounterfactualPlans> counterfactual_values{};
  StageTimings timings;
};

/// The size of the images one camera delivers (rows of width x 3 bytes).
struct CameraSize {
  int width = 0;
  int height = 0;
};

struct MonitorConfig {
  std::vector<ActionPlan> counterfactual_plans = default_counterfactual_plans();
  /// Per view, in the model's view order: the cameras' image size, when it is
  /// not the model's input size; Monitor then resizes each view (ViewResizer).
  /// Empty: every view already comes at the model's size.
  std::vector<CameraSize> camera_sizes;
  /// When set, the model's step runs there (the CUDA engine) instead of on the
  /// CPU engine; its batch and horizon must match the plans and the model.
  /// The rollout then always covers the full horizon (no deadline). It holds
  /// the latent state: give each Monitor its own.
  std::shared_ptr<StepAccelerator> accelerator;
};

class Monitor {
 public:
  /// Throws std::invalid_argument when the configuration does not fit the model.
  Monitor(const Model& model, MonitorConfig config = {});

  /// Back to the state before the first step: zero latent state, both hystereses SAFE, no margins averaged.
  void reset() noexcept;

  RiskReport step(const Observation& observation) noexcept;

  /// The CPU engine; null when an accelerator steps the model (none is built then).
  [[nodiscard]] const CpuEngine* cpu_engine() const noexcept { return engine_.get(); }
  /// "cpu" or the accelerator's name.
  [[nodiscard]] std::string_view engine_name() const noexcept;
  [[nodiscard]] const std::vector<ActionPlan>& counterfactual_plans() const noexcept { return plans_; }

 private:
  RiskReport fault(std::uint32_t faults, std::int64_t started_ns) noexcept;
  void clear_latent_state() noexcept;
  /// The model's part of a step on the CPU engine or the accelerator; fills
  /// margin, value, steps, counterfactual values and timings; false when the
  /// model's state is not finite (or the accelerator failed).
  bool run_model(const Observation& observation, std::span<const std::uint8_t* const> views, RiskReport& report,
                 std::int64_t started) noexcept;
  bool run_accelerated(const Observation& observation, std::span<const std::uint8_t* const> views, RiskReport& report,
                       std::int64_t started) noexcept;
  /// Hysteresis, risk and state of a report whose model outputs are in.
  void classify(RiskReport& report) noexcept;

  ModelMetadata metadata_;
  std::vector<ActionPlan> plans_;
  // Either the CPU engine and its rollout, or the accelerator: the engine's
  // weights and buffers (several MiB) are not held when they are not used.
  std::unique_ptr<CpuEngine> engine_;
  std::unique_ptr<Rollout> rollout_;
  Hysteresis state_hysteresis_, warning_hysteresis_;
  std::array<float, kMaxStateWindow> recent_margins_{};  ///< ring of the last state_window margins
  std::size_t recent_count_ = 0, recent_next_ = 0;
  std::uint64_t sequence_ = 0;
  AlignedBuffer h_, h_next_, z_, ego_, action_, embed_;
  std::vector<ViewResizer> resizers_;             ///< one per view, or none
  std::vector<const std::uint8_t*> model_views_;  ///< what encode() reads: resized views
  std::shared_ptr<StepAccelerator> accelerator_;
  AlignedBuffer rollout_actions_;  ///< [horizon][batch][action_dim] for the accelerator
};

}  // namespace lsre::models
