// One test clip through everything the evaluation compares (paper section V):
// Monitor with the model as shipped (the daemon's code, fed frame by frame as
// lockstep replay feeds lsred), the same model with other rollout horizons
// and discounts (the ablations), and the baselines: the emulated teacher
// asked on every frame ("VLM-Only") and a heuristic rule on current
// perception. Always-Safe needs no run.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lsre/dataset/clip.hpp"
#include "lsre/label/emulated_teacher.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/models/monitor.hpp"

namespace lsre::eval {

/// A variant of the model's rollout for an ablation.
struct RolloutVariant {
  std::string name;  ///< "K = 10", "gamma = 0.9"
  int horizon = 50;
  float gamma = 0.97F;
};

/// What Monitor reported on every frame of a clip.
struct MonitorTrace {
  std::vector<float> margin;          ///< g_t
  std::vector<float> value;           ///< V_t
  std::vector<float> state_signal;    ///< what the risk state watched: g_t averaged over the state window
  std::vector<bool> flagged;          ///< the risk state is unsafe (or FAULT: never SAFE on broken input)
  std::vector<bool> warning;          ///< the early warning is on (or FAULT)
  std::vector<std::uint32_t> faults;  ///< MonitorFault bits; where set, margin and value mean nothing
  std::vector<std::array<float, models::kMaxCounterfactualPlans>> counterfactual_values;
  std::vector<std::int64_t> step_ns;
};

/// Per frame, the risk state or the early warning: what Table II detects events and leads with.
[[nodiscard]] std::vector<bool> state_or_warning(const MonitorTrace& trace);

/// The simulator's truth for the plans the Monitor rolls out: the clip
/// branched at every kBranchEvery-th frame and driven on by each plan (the
/// held action, then the counterfactual plans) over the rollout's horizon.
struct PlanBranches {
  std::vector<int> frames;
  std::vector<std::vector<bool>> broken;  ///< [branch][plan]: a rule broken within the horizon
};

/// Frames between two branches: one a second at 10 fps, the teacher's key frames.
inline constexpr int kBranchEvery = 10;

struct ClipResult {
  dataset::ClipMeta meta;
  std::vector<bool> truth;                         ///< gt_unsafe per frame
  MonitorTrace shipped;                            ///< the model as shipped, with its counterfactual plans
  std::vector<std::vector<float>> variant_values;  ///< V_t per RolloutVariant
  std::vector<bool> teacher_every_frame;           ///< VLM-Only
  std::vector<bool> heuristic;                     ///< the perception rule
  PlanBranches branches;
};

/// The heuristic baseline, a geometric rule on current perception: unsafe
/// while the ego moves (faster than this) and an active hazard (lights on,
/// stop arm out, a closed lane) is within its rule's range. It cannot tell
/// whether the ego already complies (yielded, merged) and it does not look
/// ahead; it flags before an onset only where a hazard is active before the
/// rule is broken (a school bus whose arm is out while it still rolls).
inline constexpr double kHeuristicMovingSpeed = 0.5;  ///< m/s

/// The rule's range the heuristic uses for a clip's category (rules.hpp's RuleLimits).
[[nodiscard]] double heuristic_range_m(const std::string& category);

/// VLM-Only's teacher: the emulated teacher with the error model that
/// labelled the dataset (its teacher.json, label::read_dataset_teacher).
/// When that teacher labelled the clips, its answer on every key frame must
/// be the one labels.csv holds: the baseline is then the very teacher the
/// model learnt from, asked on every frame instead of one in ten.
struct TeacherBaseline {
  label::EmulatedTeacherErrors errors;
  bool labelled_the_clips = false;  ///< false: a VLM or an unknown teacher labelled them; nothing to check
};

class ClipEvaluator {
 public:
  /// `plans` are the shipped Monitor's counterfactual plans. Throws
  /// std::invalid_argument when the model cannot run (see Monitor) or a plan
  /// is not the simulator's two commands (acceleration, steering).
  ClipEvaluator(const models::Model& model, const std::vector<models::ActionPlan>& plans,
                const std::vector<RolloutVariant>& variants, std::string dbc_path, TeacherBaseline teacher);

  /// Runs everything over `clip`. Throws std::runtime_error naming the clip
  /// and file when its views, sizes or rig do not match the model, an image cannot
  /// be read, its labels lack gt_unsafe, it is not a simulated clip, or a key
  /// frame's teacher label is not the baseline teacher's answer. The clip's
  /// world is branched with every plan (ClipResult::branches).
  [[nodiscard]] ClipResult evaluate(const std::string& clip_folder);

 private:
  const models::Model& model_;
  std::string dbc_path_;
  TeacherBaseline teacher_;
  models::Monitor shipped_;
  std::vector<models::ActionPlan> plans_;  // the counterfactual plans, which the clip's world is branched with too
  std::vector<std::unique_ptr<models::Monitor>> variant_monitors_;  // Monitor is not movable
};

}  // namespace lsre::eval
