// An evaluation of a dataset's split, the steps `lsre eval` runs: VLM-Only's
// teacher read from the dataset, every clip through its own ClipEvaluator on
// N threads, the clips whose traces are plotted, and the report's files
// (report.json, report.md, plots.json, the plots) from a merged run. The
// command only chooses the clips, the shard and the paths.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "lsre/eval/clip_evaluation.hpp"
#include "lsre/eval/evaluation_shard.hpp"
#include "lsre/models/model_file.hpp"

namespace lsre::eval {

/// Rollouts beside the model's own (its K and gamma are chosen at
/// calibration), through the warning's band: the design's starting point and
/// its neighbours.
[[nodiscard]] const std::vector<RolloutVariant>& default_rollout_variants();

/// VLM-Only's teacher: the one of the dataset's teacher.json when it is the
/// emulated teacher, else the default error model; `description` says which,
/// for the report.
[[nodiscard]] TeacherBaseline dataset_teacher_baseline(const std::string& dataset, std::string& description);

/// A clip of the split: its folder and its place in the split's list.
struct SplitClip {
  std::string folder;
  long position = 0;
};

/// Every clip through a ClipEvaluator per thread (the default variants), in
/// clip order; on_progress(clips done) on this thread while they run. Throws
/// the first clip's error (see ClipEvaluator::evaluate).
[[nodiscard]] std::vector<ClipResult> evaluate_clips(const std::vector<SplitClip>& clips, const models::Model& model,
                                                     const TeacherBaseline& teacher, const std::string& dbc_path,
                                                     int threads, const std::function<void(std::size_t)>& on_progress);

/// The first clip of each scenario and variant, and the first normal drive,
/// among `results` (in split order): their traces written to out/traces/ and
/// their plot entries.
[[nodiscard]] std::vector<PlotCandidate> plot_candidates(const std::vector<ClipResult>& results,
                                                         const std::vector<SplitClip>& clips,
                                                         const models::Model& model, const std::filesystem::path& out,
                                                         double lead_window_s);

/// Every clip's trace, as plot_candidates() writes the chosen ones, to
/// out/traces/<clip>.csv (`lsre eval --all-traces`): where the false alarms
/// and the misses fall, drive by drive.
void write_all_traces(const std::vector<ClipResult>& results, const std::filesystem::path& out);

/// A shard's tally.json in `out` (lsre eval merge reads it back).
void write_tally_file(const EvaluationShard& run, const std::filesystem::path& out);

/// report.json, report.md and plots.json in `out` from a merged run, and the
/// plots drawn by `plot_script` (plot_risk.py; empty: none drawn). Checks that
/// the model file is still the one the shards were evaluated with. Returns
/// report.md's text. Throws naming what failed.
std::string write_report_files(const EvaluationShard& run, const std::filesystem::path& out,
                               const std::string& plot_script);

}  // namespace lsre::eval
