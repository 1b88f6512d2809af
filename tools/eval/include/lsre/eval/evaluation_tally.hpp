// EvaluationTally: everything the report is computed from, as counts and sums
// over clips: frames and hits per row, events with their lead in whole
// microseconds, where normal drives' false alarms fall, counterfactual changes
// in fixed point, a latency histogram. Counts add up exactly in any order, so
// the tallies of the shards of an evaluation (`lsre eval --shard`) merge into
// the report one run over all clips gives, figure for figure.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "lsre/eval/clip_evaluation.hpp"
#include "lsre/eval/metrics.hpp"
#include "lsre/models/model_metadata.hpp"
#include "lsre/models/monitor.hpp"

namespace lsre::eval {

/// The methods of Tables I and II, and the scenarios and variants they are tallied by.
inline const std::vector<std::string> kReportCategories = {"emergency_vehicle", "construction_zone", "school_bus"};
inline const std::vector<std::string> kReportVariants = {"indist", "fewshot"};
inline const std::vector<std::string> kReportMethods = {"Always-Safe", "Heuristic", "VLM-Only", "LSRE"};

/// One method's flags over the normal drives: its frames and its spread.
struct FalseAlarmTally {
  FrameCounts frames;
  DriveSpreadCounts spread;
};

/// One ablation row: a signal through a band, over the scenario clips and the normal drives.
struct AblationTally {
  std::string name;
  bool hysteresis = true;
  FrameCounts scenario;
  FrameCounts normal;
  EventSummary events;
};

/// A counterfactual plan's change of V_t over one category's frames, in units
/// of 1e-9 (exact sums).
struct ValueChangeCounts {
  std::int64_t unsafe_change_nano = 0;
  std::int64_t safe_change_nano = 0;
  long unsafe_frames = 0;
  long safe_frames = 0;
  long unsafe_raised = 0;
  ValueChangeCounts& operator+=(const ValueChangeCounts& other) noexcept;
};

/// How far the held action's V_t moves from one tick to the next on a
/// category's safe frames, in units of 1e-9: the noise a plan's change is
/// read against.
struct ValueNoiseCounts {
  std::int64_t tick_change_nano = 0;  ///< sum of |V_t - V_{t-1}|
  long ticks = 0;
  ValueNoiseCounts& operator+=(const ValueNoiseCounts& other) noexcept;
};

/// One counterfactual plan's changes of V_t, by clip category.
struct CounterfactualTally {
  std::string plan;
  std::map<std::string, ValueChangeCounts> by_category;
};

/// A plan's V against the simulator's branches over one category's branch
/// frames: V below the warning band's centre ("warned") against a rule broken
/// within the rollout's horizon with the ego following the plan ("broken").
struct BranchAgreementCounts {
  long pairs = 0;
  long agreed = 0;
  long broken = 0;
  long warned = 0;
  BranchAgreementCounts& operator+=(const BranchAgreementCounts& other) noexcept;
};

/// One plan's agreement with the simulator, by clip category: the held action
/// first, then the counterfactual plans.
struct BranchCheckTally {
  std::string plan;
  std::map<std::string, BranchAgreementCounts> by_category;
};

/// The name of the held action's row in the branch check.
inline constexpr const char* kHeldActionPlan = "held action";

struct EvaluationTally {
  long clips = 0;
  long frames = 0;
  long fault_frames = 0;
  std::uint64_t lowest_seed = UINT64_MAX;
  std::uint64_t highest_seed = 0;
  std::int64_t normal_drive_us = 0;  ///< the normal drives' length
  /// Table I: "category/variant/method", category "overall" for all scenarios.
  std::map<std::string, FrameCounts> frame_detection;
  /// Table II: "method/category", category "overall" for all scenarios.
  std::map<std::string, EventSummary> events;
  /// Table III: by method ("LSRE", "LSRE w/o filter", "LSRE warning", ...).
  std::map<std::string, FalseAlarmTally> false_alarms;
  std::vector<AblationTally> ablations;  ///< in the report's order
  std::vector<CounterfactualTally> counterfactuals;
  std::map<std::string, ValueNoiseCounts> value_noise;  ///< by clip category
  std::vector<BranchCheckTally> branch_checks;          ///< the held action, then the counterfactual plans
  std::map<std::int64_t, long> step_us;                 ///< Monitor::step times, microseconds -> steps

  /// Adds `other` (another shard's clips). Throws std::invalid_argument when
  /// the two were not tallied with the same ablations and plans.
  EvaluationTally& operator+=(const EvaluationTally& other);
};

/// What a tally is scored with: the model's bands and rollout, the plans and
/// variants the clips ran with, the lead window.
struct TallySettings {
  models::ModelMetadata model;
  std::vector<models::ActionPlan> plans;
  std::vector<RolloutVariant> variants;
  double lead_window_s = 3.0;
};

/// An empty tally with the ablation and counterfactual rows `settings` asks for.
[[nodiscard]] EvaluationTally empty_tally(const TallySettings& settings);

/// Adds one clip's result to `tally` (made by empty_tally with the same settings).
void add_clip(EvaluationTally& tally, const ClipResult& clip, const TallySettings& settings);

/// The share of steps at or below the returned time, in milliseconds: the
/// step at index round(share * (steps - 1)) in sorted order; 0 when empty.
[[nodiscard]] double step_percentile_ms(const std::map<std::int64_t, long>& step_us, double share);

[[nodiscard]] nlohmann::json tally_to_json(const EvaluationTally& tally);
/// The inverse of tally_to_json. Throws std::runtime_error "<where>: <field>: ..."
/// for a missing field, a value of the wrong type or a negative count.
[[nodiscard]] EvaluationTally tally_from_json(const nlohmann::json& json, const std::string& where);

}  // namespace lsre::eval
