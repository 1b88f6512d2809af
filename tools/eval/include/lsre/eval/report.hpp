// The evaluation report: the paper's Tables I-IV, the ablations and the
// counterfactual rollouts, computed from every test clip's ClipResult, as
// JSON (report.json) and as Markdown (stdout and report.md), each figure next
// to the paper's where the paper has one.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "lsre/eval/clip_evaluation.hpp"
#include "lsre/eval/evaluation_tally.hpp"
#include "lsre/models/model_metadata.hpp"

namespace lsre::eval {

/// What the report states at its top, and how it scores.
struct ReportContext {
  std::string dataset;
  std::string split = "test";
  std::string model_path;
  std::string model_sha256;
  std::string dataset_seeds;  ///< how the clips were made ("lsre sim dataset --preset paper, first seed 1")
  std::string engine = "cpu (Eigen), one thread per clip";
  int threads = 1;
  std::string teacher = "the emulated teacher, default error model (seed 7)";  ///< who VLM-Only asks
  double lead_window_s = 3.0;  ///< flags up to this long before an onset count as early warnings
  double seconds = 0.0;        ///< the run's wall time
};

/// The report of a tally (one run's clips, or the merged shards of one).
[[nodiscard]] nlohmann::json build_report(const EvaluationTally& tally, const models::ModelMetadata& model,
                                          const ReportContext& context);

/// The report of `clips`, tallied first. `plans` are the counterfactual plans the clips were evaluated with.
[[nodiscard]] nlohmann::json build_report(const std::vector<ClipResult>& clips, const models::ModelMetadata& model,
                                          const std::vector<models::ActionPlan>& plans,
                                          const std::vector<RolloutVariant>& variants, const ReportContext& context);

[[nodiscard]] std::string report_markdown(const nlohmann::json& report);

}  // namespace lsre::eval
