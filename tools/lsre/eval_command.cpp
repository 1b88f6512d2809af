// `lsre eval` (see eval_command.hpp).
#include "eval_command.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "lsre/daemon/sha256.hpp"
#include "lsre/dataset/splits.hpp"
#include "lsre/eval/clip_evaluation.hpp"
#include "lsre/eval/report.hpp"
#include "lsre/eval/risk_trace.hpp"
#include "lsre/label/dataset_teacher.hpp"
#include "lsre/models/model_file.hpp"
#include "progress_line.hpp"
#include "sim_command.hpp"

namespace lsre::tools {
namespace {

namespace fs = std::filesystem;

struct EvalOptions {
  std::string preset;  ///< paper or tiny: make the dataset when it is missing
  std::string dataset;
  std::string model = LSRE_MODELS_DIR "/lsre-v1.safetensors";
  std::string out = "eval";
  std::string split = "test";
  std::string dbc = LSRE_CONFIG_DIR "/ego.dbc";
  int threads = 2;
  double lead_window_s = 3.0;
  bool plots = true;
};

// Rollouts beside the model's own (its K and gamma are chosen at calibration),
// through the warning's band: the design's starting point and its neighbours.
const std::vector<eval::RolloutVariant> kVariants = {{"K = 10, gamma = 0.97", 10, 0.97F},
                                                     {"K = 25, gamma = 0.97", 25, 0.97F},
                                                     {"K = 50, gamma = 0.97", 50, 0.97F},
                                                     {"K = 50, gamma = 0.90", 50, 0.90F},
                                                     {"K = 50, gamma = 0.99", 50, 0.99F}};

std::vector<std::string> split_clips(const dataset::DatasetSplits& splits, const std::string& split,
                                     const std::string& folder) {
  const std::vector<std::string>* names = split == "train" ? &splits.all.train
                                          : split == "val" ? &splits.all.val
                                                           : &splits.all.test;
  if (names->empty()) throw std::runtime_error(folder + "/splits.json: the " + split + " split is empty");
  std::vector<std::string> clips;
  for (const std::string& name : *names) clips.push_back(splits.clip_path(name));
  return clips;
}

/// VLM-Only's teacher: the one of the dataset's teacher.json when it is the
/// emulated teacher; `description` says which it is for the report.
eval::TeacherBaseline teacher_baseline(const std::string& dataset, std::string& description) {
  const label::DatasetTeacher teacher = label::read_dataset_teacher(dataset);
  eval::TeacherBaseline baseline;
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

/// Every clip through a ClipEvaluator per thread, in clip order.
std::vector<eval::ClipResult> evaluate_clips(const std::vector<std::string>& clips, const models::Model& model,
                                             const eval::TeacherBaseline& teacher, const EvalOptions& options) {
  std::vector<eval::ClipResult> results(clips.size());
  std::atomic<std::size_t> next{0};
  std::atomic<long> done{0};
  std::mutex error_mutex;
  std::exception_ptr error;  // read only after the workers are joined
  std::atomic<bool> failed{false};
  const auto work = [&] {
    try {
      eval::ClipEvaluator evaluator(model, models::default_counterfactual_plans(), kVariants, options.dbc, teacher);
      for (std::size_t i = next++; i < clips.size() && !failed; i = next++) {
        results[i] = evaluator.evaluate(clips[i]);
        ++done;
      }
    } catch (...) {
      const std::lock_guard lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> threads;
  for (int i = 0; i < options.threads; ++i) threads.emplace_back(work);
  ProgressLine progress("lsre eval", static_cast<double>(clips.size()), "clips");
  while (done < static_cast<long>(clips.size()) && !failed) {
    progress.update(static_cast<double>(done), "");
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  for (std::thread& thread : threads) thread.join();
  if (error) std::rethrow_exception(error);
  progress.finish(std::to_string(clips.size()) + " clips");
  return results;
}

std::string seeds_of(const std::vector<eval::ClipResult>& clips, const EvalOptions& options) {
  std::uint64_t low = UINT64_MAX, high = 0;
  for (const eval::ClipResult& clip : clips) {
    low = std::min(low, clip.meta.seed);
    high = std::max(high, clip.meta.seed);
  }
  std::string text = "clip seeds " + std::to_string(low) + "–" + std::to_string(high);
  if (!options.preset.empty()) text = "lsre sim dataset --preset " + options.preset + ", " + text;
  return text;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream file(path);
  file << text;
  file.close();
  if (!file) throw std::runtime_error(path.string() + ": write failed");
}

/// The first test clip of each scenario and variant, and the first normal drive.
std::vector<const eval::ClipResult*> clips_to_plot(const std::vector<eval::ClipResult>& clips) {
  std::map<std::string, const eval::ClipResult*> first;
  for (const eval::ClipResult& clip : clips) first.emplace(clip.meta.category + "/" + clip.meta.variant, &clip);
  std::vector<const eval::ClipResult*> chosen;
  for (const auto& [key, clip] : first) chosen.push_back(clip);
  return chosen;
}

/// plot_risk.py with Debian's interpreter (which python3-matplotlib belongs
/// to, not whatever python3 is first on PATH), its output to /dev/null; no
/// shell, so no path needs quoting. Returns its exit status.
int run_plot_script(const std::string& plots_json, const std::string& folder) {
  std::string interpreter = "/usr/bin/python3", script = LSRE_TOOLS_DIR "/eval/plot_risk.py";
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

void write_plots(const std::vector<eval::ClipResult>& clips, const models::Model& model, const EvalOptions& options) {
  const fs::path traces = fs::path(options.out) / "traces";
  fs::create_directories(traces);
  nlohmann::json entries = nlohmann::json::array();
  for (const eval::ClipResult* clip : clips_to_plot(clips)) {
    const std::string csv = (traces / (fs::path(clip->meta.folder).filename().string() + ".csv")).string();
    eval::write_risk_trace_csv(csv, *clip);
    entries.push_back(eval::plot_entry(*clip, model.metadata, csv, options.lead_window_s));
  }
  write_text(fs::path(options.out) / "plots.json", entries.dump(2) + "\n");
  if (!options.plots) return;
  if (run_plot_script((fs::path(options.out) / "plots.json").string(), (fs::path(options.out) / "plots").string()) !=
      0) {
    throw std::runtime_error(
        "plot_risk.py failed (it needs python3-matplotlib: tools/install-dependencies.sh); the tables are written, "
        "--no-plots skips the plots");
  }
}

int run_eval(EvalOptions options) {
  const auto started = std::chrono::steady_clock::now();
  if (!options.preset.empty()) {
    if (options.dataset.empty()) options.dataset = "data/" + options.preset;
    if (!fs::exists(fs::path(options.dataset) / "splits.json")) {
      std::printf("lsre eval: no dataset in %s: making the %s preset there\n", options.dataset.c_str(),
                  options.preset.c_str());
      write_dataset_preset(options.preset, options.dataset);
    }
  }
  if (options.dataset.empty()) throw std::invalid_argument("--dataset (or --preset) is required");
  const models::Model model = models::load_model(options.model);
  const std::vector<std::string> clips =
      split_clips(dataset::load_splits(options.dataset), options.split, options.dataset);
  eval::ReportContext context;
  const eval::TeacherBaseline teacher = teacher_baseline(options.dataset, context.teacher);
  const std::vector<eval::ClipResult> results = evaluate_clips(clips, model, teacher, options);

  context.dataset = options.dataset;
  context.split = options.split;
  context.model_path = options.model;
  context.model_sha256 = daemon::sha256_of_file(options.model);
  context.dataset_seeds = seeds_of(results, options);
  context.threads = options.threads;
  context.lead_window_s = options.lead_window_s;
  context.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const nlohmann::json report =
      eval::build_report(results, model.metadata, models::default_counterfactual_plans(), kVariants, context);
  fs::create_directories(options.out);
  write_text(fs::path(options.out) / "report.json", report.dump(2) + "\n");
  const std::string markdown = eval::report_markdown(report);
  write_text(fs::path(options.out) / "report.md", markdown);
  write_plots(results, model, options);
  std::fputs(markdown.c_str(), stdout);
  std::printf("lsre eval: report.md, report.json, plots.json%s in %s\n", options.plots ? " and plots/" : "",
              options.out.c_str());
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
  command->callback([options, &exit_code] {
    try {
      exit_code = run_eval(*options);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "lsre eval: %s\n", error.what());
      exit_code = 2;
    }
  });
}

}  // namespace lsre::tools
