// EvaluationShard: what one `lsre eval` run leaves in tally.json: its tally,
// what it ran on (dataset, split, model and its SHA-256, teacher, lead
// window), which shard of how many it was, and its candidates for the plots.
// `lsre eval merge` checks that a set of them are all the shards of one
// evaluation, each once, and adds them up; a run over all clips is the one
// shard 0/1 and goes through the same merge, so the two give the same report.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "lsre/dataset/shard.hpp"
#include "lsre/eval/evaluation_tally.hpp"

namespace lsre::eval {

/// A clip whose trace a shard kept for the plots: the first of its category
/// and variant among the shard's clips.
struct PlotCandidate {
  std::string key;        ///< "category/variant"
  long position = 0;      ///< the clip's place in the split's list: the lowest one is plotted
  std::string trace_csv;  ///< its trace, relative to the shard's folder ("traces/NAME.csv")
  nlohmann::json entry;   ///< its plots.json entry (risk_trace.hpp), "csv" left to the merge
};

struct EvaluationShard {
  dataset::Shard shard;
  std::string dataset;
  std::string preset;  ///< the preset that made the dataset, if lsre eval made it
  std::string split;
  std::string model_path;
  std::string model_sha256;
  std::string teacher;  ///< who VLM-Only asks (ReportContext::teacher)
  double lead_window_s = 3.0;
  int threads = 1;
  double seconds = 0.0;  ///< this shard's wall time
  EvaluationTally tally;
  std::vector<PlotCandidate> plots;
};

[[nodiscard]] nlohmann::json shard_to_json(const EvaluationShard& shard);
/// Throws std::runtime_error "<where>: <field>: ..." on a missing or malformed field.
[[nodiscard]] EvaluationShard shard_from_json(const nlohmann::json& json, const std::string& where);

/// All the shards of one evaluation added up: the merged tally, the plot
/// candidates with the lowest position per key, the slowest shard's seconds.
/// Throws std::invalid_argument naming the shard and the field when one is
/// missing or given twice, the counts differ, or they were not run on the
/// same dataset, split, model, teacher and lead window.
[[nodiscard]] EvaluationShard merge_shards(const std::vector<EvaluationShard>& shards);

}  // namespace lsre::eval
