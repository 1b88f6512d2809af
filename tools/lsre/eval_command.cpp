// `lsre eval` (see eval_command.hpp).
#include "eval_command.hpp"

#include "default_paths.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>

#include "lsre/dataset/json_file.hpp"
#include "lsre/dataset/recordings.hpp"
#include "lsre/dataset/shard.hpp"
#include "lsre/dataset/splits.hpp"
#include "lsre/eval/evaluation_run.hpp"
#include "lsre/eval/evaluation_shard.hpp"
#include "lsre/eval/evaluation_tally.hpp"
#include "lsre/eval/recording_score.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/models/sha256.hpp"
#include "progress_line.hpp"
#include "shard_options.hpp"
#include "sim_command.hpp"

namespace lsre::tools {
namespace {

namespace fs = std::filesystem;

struct EvalOptions {
  std::string preset;  ///< paper or tiny: make the dataset when it is missing
  std::string dataset;
  std::string model = default_model();
  std::string out = "eval";
  std::string split = "test";
  std::string dbc = default_ego_dbc();
  int threads = 2;
  double lead_window_s = 3.0;
  bool plots = true;
  bool all_traces = false;         ///< every clip's trace, not only the plotted ones
  std::string shard;               ///< INDEX/COUNT: evaluate only this shard's clips
  int shards = 0;                  ///< COUNT, the index from the scheduler's environment
  std::vector<std::string> merge;  ///< `lsre eval merge`: the shards' output folders
};

/// The split's clips that belong to `shard`, in the split's order.
std::vector<eval::SplitClip> split_clips(const dataset::DatasetSplits& splits, const std::string& split,
                                         const std::string& folder, const dataset::Shard& shard) {
  const std::vector<std::string>* names = split == "train" ? &splits.all.train
                                          : split == "val" ? &splits.all.val
                                                           : &splits.all.test;
  if (names->empty()) throw std::runtime_error(folder + "/splits.json: the " + split + " split is empty");
  std::vector<eval::SplitClip> clips;
  for (std::size_t i = 0; i < names->size(); ++i) {
    if (shard.owns((*names)[i])) clips.push_back({splits.clip_path((*names)[i]), static_cast<long>(i)});
  }
  return clips;
}

/// report.json, report.md, plots.json and the plots in `out`, from the merged run.
void write_report(const eval::EvaluationShard& run, const fs::path& out, bool plots) {
  const std::string markdown = eval::write_report_files(run, out, plots ? default_plot_script() : "");
  std::fputs(markdown.c_str(), stdout);
  std::printf("lsre eval: report.md, report.json, plots.json%s in %s\n", plots ? " and plots/" : "",
              out.string().c_str());
}

/// A shard's tally.json, its trace paths made relative to the working directory.
eval::EvaluationShard read_shard(const fs::path& folder) {
  const std::string path = (folder / "tally.json").string();
  const nlohmann::json json = dataset::read_json_file(path, "(merge the --out folders of lsre eval --shard runs)");
  eval::EvaluationShard shard = eval::shard_from_json(json, path);
  for (eval::PlotCandidate& plot : shard.plots) plot.trace_csv = (folder / plot.trace_csv).string();
  return shard;
}

int run_eval(EvalOptions options) {
  const auto started = std::chrono::steady_clock::now();
  const dataset::Shard shard = dataset::chosen_shard(options.shard, options.shards);
  std::string preset_used;
  if (!options.preset.empty()) {
    if (options.dataset.empty()) options.dataset = "data/" + options.preset;
    if (!fs::exists(fs::path(options.dataset) / "splits.json")) {
      if (!shard.is_whole()) {
        throw std::invalid_argument(options.dataset +
                                    ": no dataset; make it before the shards start (lsre sim "
                                    "dataset --preset " +
                                    options.preset + " --out " + options.dataset + ")");
      }
      std::printf("lsre eval: no dataset in %s: making the %s preset there\n", options.dataset.c_str(),
                  options.preset.c_str());
      write_dataset_preset(options.preset, options.dataset);
    }
    preset_used = options.preset;
  }
  if (options.dataset.empty()) throw std::invalid_argument("--dataset (or --preset) is required");
  const models::Model model = models::load_model(options.model);
  const std::vector<eval::SplitClip> clips =
      split_clips(dataset::load_splits(options.dataset), options.split, options.dataset, shard);
  eval::EvaluationShard run;
  run.shard = shard;
  run.dataset = options.dataset;
  run.preset = preset_used;
  run.split = options.split;
  run.model_path = options.model;
  run.model_sha256 = models::sha256_of_file(options.model);
  run.lead_window_s = options.lead_window_s;
  run.threads = options.threads;
  const eval::TeacherBaseline teacher = eval::dataset_teacher_baseline(options.dataset, run.teacher);
  ProgressLine progress("lsre eval", static_cast<double>(clips.size()), "clips");
  const std::vector<eval::ClipResult> results =
      eval::evaluate_clips(clips, model, teacher, options.dbc, options.threads,
                           [&](std::size_t done) { progress.update(static_cast<double>(done), ""); });
  progress.finish(std::to_string(clips.size()) + " clips");
  const eval::TallySettings settings{model.metadata, models::default_counterfactual_plans(),
                                     eval::default_rollout_variants(), options.lead_window_s};
  run.tally = eval::empty_tally(settings);
  for (const eval::ClipResult& result : results) eval::add_clip(run.tally, result, settings);
  fs::create_directories(options.out);
  run.plots = eval::plot_candidates(results, clips, model, options.out, options.lead_window_s);
  if (options.all_traces) eval::write_all_traces(results, options.out);
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  eval::write_tally_file(run, options.out);
  if (!shard.is_whole()) {
    std::printf("lsre eval: shard %s: %zu of the split's clips, tally.json in %s (lsre eval merge builds the report)\n",
                shard.name().c_str(), clips.size(), options.out.c_str());
    return 0;
  }
  write_report(eval::merge_shards({read_shard(options.out)}), options.out, options.plots);
  return 0;
}

int run_merge(const EvalOptions& options) {
  std::vector<eval::EvaluationShard> shards;
  for (const std::string& folder : options.merge) shards.push_back(read_shard(folder));
  const eval::EvaluationShard merged = eval::merge_shards(shards);
  write_report(merged, options.out, options.plots);
  return 0;
}

/// lsre eval recordings: lsred's recordings against their teacher labels.
int run_recordings(const std::string& spool, const std::string& out) {
  std::vector<eval::RecordingScore> scores;
  for (const std::string& folder : dataset::recordings_in(spool)) scores.push_back(eval::score_recording(folder));
  const std::string markdown = eval::recordings_markdown(scores);
  fs::create_directories(out);
  std::ofstream(fs::path(out) / "recordings.md") << markdown;
  std::ofstream(fs::path(out) / "recordings.json") << eval::recordings_json(scores);
  std::printf("%s\n(also %s/recordings.md and recordings.json)\n", markdown.c_str(), out.c_str());
  return 0;
}

}  // namespace

void add_eval_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<EvalOptions>();
  CLI::App* command = app.add_subcommand("eval", "The paper's tables and plots for a model on a dataset's test clips");
  command->add_option("--preset", options->preset, "paper or tiny: make the dataset (in --dataset) when missing")
      ->check(CLI::IsMember({"paper", "tiny"}));
  command->add_option("--dataset", options->dataset, "A dataset folder with splits.json (default data/<preset>)");
  command->add_option("--model", options->model, "The model file")->capture_default_str();
  command->add_option("--out", options->out, "Where report.md, report.json and the plots go")->capture_default_str();
  command->add_option("--split", options->split, "Which split to evaluate")
      ->check(CLI::IsMember({"train", "val", "test"}))
      ->capture_default_str();
  command->add_option("--dbc", options->dbc, "The ego-state DBC of the clips' can.log")->capture_default_str();
  command->add_option("--threads", options->threads, "Clips evaluated at once")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--lead-window", options->lead_window_s, "Seconds before an onset in which a flag is a warning")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  command->add_flag("!--no-plots", options->plots, "Write the plot data but do not draw the PNGs");
  command->add_flag("--all-traces", options->all_traces,
                    "Write every clip's trace to traces/, not only the plotted clips'");
  add_shard_options(command, options->shard, options->shards,
                    "evaluate this shard's clips only and write tally.json for lsre eval merge");
  CLI::App* merge = command->add_subcommand("merge", "The report of all the shards of an evaluation");
  merge->add_option("shards", options->merge, "The shards' --out folders (each with its tally.json)")->required();
  merge->add_option("--out", options->out, "Where report.md, report.json and the plots go")->capture_default_str();
  merge->add_flag("!--no-plots", options->plots, "Write the plot data but do not draw the PNGs");
  auto spool = std::make_shared<std::string>();
  CLI::App* recordings = command->add_subcommand(
      "recordings", "lsred's recordings (no ground truth): what the monitor said against the teacher's labels");
  recordings->add_option("spool", *spool, "The recorder's spool folder ([recorder] spool)")->required();
  recordings->add_option("--out", options->out, "Where recordings.md and recordings.json go")->capture_default_str();
  const auto guarded = [&exit_code](const char* name, const std::function<int()>& body) {
    try {
      exit_code = body();
    } catch (const std::exception& error) {
      std::fprintf(stderr, "%s: %s\n", name, error.what());
      exit_code = 2;
    }
  };
  command->callback([options, merge, recordings, guarded] {
    if (merge->parsed() || recordings->parsed()) return;
    guarded("lsre eval", [options] { return run_eval(*options); });
  });
  merge->callback([options, guarded] { guarded("lsre eval merge", [options] { return run_merge(*options); }); });
  recordings->callback([options, spool, guarded] {
    guarded("lsre eval recordings", [options, spool] { return run_recordings(*spool, options->out); });
  });
}

}  // namespace lsre::tools
