// Rollout: imagines the next K steps in the world model's latent space and
// turns the classifier's margins along the way into the future value
//   V = sum_{k=0..K} gamma^k g(f_{t+k}) / sum_{k=0..K} gamma^k
// (docs/architecture.md section 4; negative means unsafe). Column 0 is the vehicle's own
// plan (the current action held, or a supplied trajectory); further columns
// are counterfactual plans rolled out in the same batched products, so a
// planner learns which action lowers the semantic risk. Anytime: given a
// deadline it stops early and says how many steps it took.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "lsre/models/aligned_buffer.hpp"
#include "lsre/models/cpu_engine.hpp"

namespace lsre::models {

/// A counterfactual plan: a constant raw action; NaN entries hold the
/// current action's value (for example brake gently: {-2.0, NaN}).
struct ActionPlan {
  std::string name;
  std::vector<float> action;
};

/// The plans a Monitor rolls out by default beside the vehicle's own.
std::vector<ActionPlan> default_counterfactual_plans();

struct RolloutResult {
  int steps = 0;  ///< steps imagined (K unless the deadline cut it short)
  bool cut_short = false;
  float value = 0.0F;                            ///< V of the vehicle's own plan
  std::span<const float> counterfactual_values;  ///< V per counterfactual plan, in plan order
};

/// Throws std::invalid_argument naming the plan when a plan does not have
/// `action_dim` values, or the model's actions do not fit the rollout's
/// stack buffer.
void check_counterfactual_plans(const std::vector<ActionPlan>& plans, int action_dim);

/// The normalised action of every rollout column at every step,
/// [horizon][1 + plans][action_dim], as Rollout::run uses them: column 0 the
/// own plan (`planned_actions` when it holds horizon x action_dim raw
/// actions, else `action_raw` held), then each plan's action (NaN: held).
/// What an accelerator's rollout takes.
void fill_rollout_actions(const Normalisation& normalisation, const std::vector<ActionPlan>& plans,
                          const float* action_raw, std::span<const float> planned_actions, int horizon,
                          float* out) noexcept;

class Rollout {
 public:
  /// `engine` must have max_batch() >= 1 + plans.size().
  Rollout(CpuEngine& engine, std::vector<ActionPlan> plans);

  /// Rolls out `horizon` steps from the posterior state (h, z), whose margin
  /// is `margin_now`. `action_raw` is the current action (held by the own
  /// plan unless `planned_actions` gives horizon x action_dim raw actions).
  /// Stops after the step that reaches `deadline_ns` (0: no deadline).
  RolloutResult run(const float* h, const float* z, float margin_now, const float* action_raw,
                    std::span<const float> planned_actions, int horizon, std::int64_t deadline_ns) noexcept;

  [[nodiscard]] const std::vector<ActionPlan>& plans() const noexcept { return plans_; }
  [[nodiscard]] int batch() const noexcept { return batch_; }

 private:
  CpuEngine& engine_;
  std::vector<ActionPlan> plans_;
  int batch_;
  AlignedBuffer h_, h_next_, z_, actions_, margins_, weighted_sums_, values_;
};

}  // namespace lsre::models
