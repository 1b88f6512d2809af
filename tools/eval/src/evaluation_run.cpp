// The steps of an evaluation run (see evaluation_run.hpp).
#include "lsre/eval/evaluation_run.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>

#include "lsre/dataset/parallel_run.hpp"
#include "lsre/eval/report.hpp"
#include "lsre/eval/risk_trace.hpp"
#include "lsre/label/dataset_teacher.hpp"
#include "lsre/models/sha256.hpp"

namespace lsre::eval {
namespace {

namespace fs = std::filesystem;

std::string seeds_of(const EvaluationShard& run) {
  std::string text =
      "clip seeds " + std::to_string(run.tally.lowest_seed) + "–" + std::to_string(run.tally.highest_seed);
  if (!run.preset.empty()) text = "lsre sim dataset --preset " + run.preset + ", " + text;
  return text;
}

/// Where a clip's trace goes, relative to the report's folder.
std::string trace_name(const ClipResult& result) {
  return "traces/" + fs::path(result.meta.folder).filename().string() + ".csv";
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream file(path);
  file << text;
  file.close();
  if (!file) throw std::runtime_error(path.string() + ": write failed");
}

/// plot_risk.py with Debian's interpreter (which python3-matplotlib belongs
/// to, not whatever python3 is first on PATH), its output to /dev/null; no
/// shell, so no path needs quoting. Returns its exit status.
int run_plot_script(const std::string& plot_script, const std::string& plots_json, const std::string& folder) {
  std::string interpreter = "/usr/bin/python3", script = plot_script;
  std::string json = plots_json, out = folder;
  char* argv[] = {interpreter.data(), script.data(), json.data(), out.data(), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t child = 0;
  const int spawned = posix_spawn(&child, interpreter.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -1;
  int status = 0;
  if (waitpid(child, &status, 0) != child) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

const std::vector<RolloutVariant>& default_rollout_variants() {
  static const std::vector<RolloutVariant> variants = {{"K = 10, gamma = 0.97", 10, 0.97F},
                                                       {"K = 25, gamma = 0.97", 25, 0.97F},
                                                       {"K = 50, gamma = 0.97", 50, 0.97F},
                                                       {"K = 50, gamma = 0.90", 50, 0.90F},
                                                       {"K = 50, gamma = 0.99", 50, 0.99F}};
  return variants;
}

TeacherBaseline dataset_teacher_baseline(const std::string& dataset, std::string& description) {
  const label::DatasetTeacher teacher = label::read_dataset_teacher(dataset);
  TeacherBaseline baseline;
  if (teacher.teacher == "sim") {
    baseline.errors = *teacher.errors;
    baseline.labelled_the_clips = true;
    description = "the emulated teacher that labelled the dataset (teacher.json: seed " +
                  std::to_string(baseline.errors.seed) + ", a key frame every " + std::to_string(teacher.every) +
                  "; its answer on every key frame checked against labels.csv)";
  } else {
    description = std::string("the emulated teacher, default error model (seed 7); not the dataset's teacher: ") +
                  (teacher.teacher == "vlm" ? "a VLM labelled it (teacher.json)" : "it has no teacher.json");
  }
  return baseline;
}

std::vector<ClipResult> evaluate_clips(const std::vector<SplitClip>& clips, const models::Model& model,
                                       const TeacherBaseline& teacher, const std::string& dbc_path, int threads,
                                       const std::function<void(std::size_t)>& on_progress) {
  std::vector<ClipResult> results(clips.size());
  dataset::ParallelRun run;
  run.threads = threads;
  run.on_progress = on_progress;
  dataset::run_in_parallel(clips.size(), run, [&](std::size_t) -> dataset::ParallelItem {
    // Monitor is not movable: the evaluator lives on the heap, one per thread.
    auto evaluator = std::make_shared<ClipEvaluator>(model, models::default_counterfactual_plans(),
                                                     default_rollout_variants(), dbc_path, teacher);
    return [&, evaluator](std::size_t i) { results[i] = evaluator->evaluate(clips[i].folder); };
  });
  return results;
}

std::vector<PlotCandidate> plot_candidates(const std::vector<ClipResult>& results, const std::vector<SplitClip>& clips,
                                           const models::Model& model, const fs::path& out, double lead_window_s) {
  fs::create_directories(out / "traces");
  std::map<std::string, std::size_t> first;
  for (std::size_t i = 0; i < results.size(); ++i) {
    first.emplace(results[i].meta.category + "/" + results[i].meta.variant, i);
  }
  std::vector<PlotCandidate> candidates;
  for (const auto& [key, i] : first) {
    const std::string name = trace_name(results[i]);
    write_risk_trace_csv((out / name).string(), results[i]);
    candidates.push_back({key, clips[i].position, name, plot_entry(results[i], model.metadata, "", lead_window_s)});
  }
  return candidates;
}

void write_all_traces(const std::vector<ClipResult>& results, const fs::path& out) {
  fs::create_directories(out / "traces");
  for (const ClipResult& result : results) write_risk_trace_csv((out / trace_name(result)).string(), result);
}

void write_tally_file(const EvaluationShard& run, const fs::path& out) {
  write_text(out / "tally.json", shard_to_json(run).dump(1) + "\n");
}

std::string write_report_files(const EvaluationShard& run, const fs::path& out, const std::string& plot_script) {
  const models::Model model = models::load_model(run.model_path);
  const std::string sha256 = models::sha256_of_file(run.model_path);
  if (sha256 != run.model_sha256) {
    throw std::runtime_error(run.model_path + ": SHA-256 is " + sha256 + ", but the shards were evaluated with " +
                             run.model_sha256);
  }
  ReportContext context;
  context.dataset = run.dataset;
  context.split = run.split;
  context.model_path = run.model_path;
  context.model_sha256 = run.model_sha256;
  context.dataset_seeds = seeds_of(run);
  context.teacher = run.teacher;
  context.threads = run.threads;
  context.lead_window_s = run.lead_window_s;
  context.seconds = run.seconds;
  const nlohmann::json report = build_report(run.tally, model.metadata, context);
  fs::create_directories(out / "traces");
  write_text(out / "report.json", report.dump(2) + "\n");
  const std::string markdown = report_markdown(report);
  write_text(out / "report.md", markdown);
  nlohmann::json entries = nlohmann::json::array();
  for (const PlotCandidate& plot : run.plots) {
    const fs::path csv = out / "traces" / fs::path(plot.trace_csv).filename();
    if (!fs::exists(csv) || !fs::equivalent(plot.trace_csv, csv)) {
      fs::copy_file(plot.trace_csv, csv, fs::copy_options::overwrite_existing);
    }
    nlohmann::json entry = plot.entry;
    entry["csv"] = csv.string();
    entries.push_back(entry);
  }
  write_text(out / "plots.json", entries.dump(2) + "\n");
  if (!plot_script.empty() &&
      run_plot_script(plot_script, (out / "plots.json").string(), (out / "plots").string()) != 0) {
    throw std::runtime_error(
        "plot_risk.py failed (it needs python3-matplotlib: tools/install-dependencies.sh); the tables are written, "
        "--no-plots skips the plots");
  }
  return markdown;
}

}  // namespace lsre::eval
