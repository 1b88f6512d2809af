// `lsre sim` (see sim_command.hpp).
#include "sim_command.hpp"

#include "default_paths.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "lsre/dataset/parallel_run.hpp"
#include "lsre/dataset/shard.hpp"
#include "lsre/dataset/splits.hpp"
#include "lsre/sim/clip_writer.hpp"
#include "lsre/sim/dataset_preset.hpp"
#include "lsre/sim/preview.hpp"
#include "lsre/sim/renderer.hpp"
#include "lsre/sim/scenario.hpp"
#include "progress_line.hpp"
#include "shard_options.hpp"

namespace lsre::tools {
namespace {

namespace fs = std::filesystem;

struct SimOptions {
  std::string scenario = "normal";
  std::string variant = "indist";
  std::string ego_driving = "scripted";
  int clips = 1;
  std::uint64_t seed = 1;
  std::string size = "64";  // "64" or "384x216"
  std::string fov;          // "front,left,right,rear" in degrees; empty: the default rig
  double duration_s = 10.0;
  std::string out;
  bool force = false;
  std::string preview;
  std::vector<int> preview_frames = {0, 30, 60, 90};
  std::string preset = "paper";
  int threads = 2;
  std::string dbc = default_ego_dbc();
  std::string shard;  ///< dataset: INDEX/COUNT, make only this shard's clips
  int shards = 0;     ///< dataset: COUNT, the index from the scheduler's environment
};

/// "64" (square) or "384x216"; each side 16..2048. Throws std::invalid_argument saying what is accepted.
std::pair<int, int> parse_size(const std::string& text) {
  int width = 0, height = 0;
  char separator = 0, extra = 0;
  const int fields = std::sscanf(text.c_str(), "%d%c%d%c", &width, &separator, &height, &extra);
  if (fields == 1) height = width;
  const bool well_formed = fields == 1 || (fields == 3 && separator == 'x');
  if (!well_formed || width < 16 || width > 2048 || height < 16 || height > 2048) {
    throw std::invalid_argument("--size " + text + ": expected N or WxH, each 16..2048 (the model uses 64)");
  }
  return {width, height};
}

/// "50,110,110,50": the horizontal fields of view of front, left, right and
/// rear, each 10..170 degrees; empty: the default rig. Throws
/// std::invalid_argument saying what is accepted.
std::array<double, 4> parse_fields_of_view(const std::string& text) {
  if (text.empty()) return sim::kDefaultFieldsOfView;
  std::array<double, 4> fov{};
  char extra = 0;
  const int fields = std::sscanf(text.c_str(), "%lf,%lf,%lf,%lf%c", &fov[0], &fov[1], &fov[2], &fov[3], &extra);
  const bool in_range = std::all_of(fov.begin(), fov.end(), [](double f) { return f >= 10.0 && f <= 170.0; });
  if (fields != 4 || !in_range) {
    throw std::invalid_argument("--fov " + text +
                                ": expected four fields of view in degrees, front,left,right,rear, each 10..170");
  }
  return fov;
}

/// One clip to make: its spec and folder name.
using Job = sim::PresetClip;  // a lone clip's split is empty

/// The output folder, made; one that is not empty is refused without --force,
/// except for a shard: the other shards write into it at the same time.
void prepare_output(const SimOptions& options, bool shared = false) {
  if (options.out.empty()) throw std::invalid_argument("--out: an output folder is required");
  if (fs::exists(options.out) && !fs::is_empty(options.out) && !options.force && !shared) {
    throw std::invalid_argument(options.out + ": exists and is not empty (use --force to write into it)");
  }
  fs::create_directories(options.out);
}

/// Runs the jobs on `threads` threads with a progress line; returns the summaries in job order.
std::vector<sim::ClipSummary> run_jobs(const std::vector<Job>& jobs, const SimOptions& options) {
  sim::ClipOptions clip_options;
  const auto [width, height] = parse_size(options.size);
  clip_options.width = width;
  clip_options.height = height;
  clip_options.dbc_path = options.dbc;
  clip_options.horizontal_fov_deg = parse_fields_of_view(options.fov);
  std::vector<sim::ClipSummary> summaries(jobs.size());
  ProgressLine progress("lsre sim", static_cast<double>(jobs.size()), "clips");
  std::atomic<std::size_t> last_written{0};
  dataset::ParallelRun run;
  run.threads = options.threads;
  run.on_progress = [&](std::size_t done) {
    progress.update(static_cast<double>(done), done > 0 ? jobs[last_written.load()].name : "");
  };
  dataset::run_in_parallel(jobs.size(), run, [&](std::size_t) -> dataset::ParallelItem {
    return [&](std::size_t index) {
      summaries[index] =
          sim::write_clip(jobs[index].spec, clip_options, (fs::path(options.out) / jobs[index].name).string());
      last_written = index;
    };
  });
  progress.finish(std::to_string(jobs.size()) + " clips in " + options.out);
  return summaries;
}

void print_statistics(const std::vector<Job>& jobs, const std::vector<sim::ClipSummary>& summaries) {
  std::map<std::string, std::pair<long, long>> per_category;  // unsafe frames, frames
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const std::string key = sim::category_name(jobs[i].spec);
    per_category[key].first += summaries[i].unsafe_frames;
    per_category[key].second += summaries[i].frames;
  }
  std::printf("| category | frames | unsafe |\n|---|---|---|\n");
  for (const auto& [key, counts] : per_category) {
    std::printf(
        "| %s | %ld | %.1f %% |\n", key.c_str(), counts.second,
        counts.second == 0 ? 0.0 : 100.0 * static_cast<double>(counts.first) / static_cast<double>(counts.second));
  }
}

int run_scenario(const SimOptions& options) {
  const auto scenario = sim::scenario_named(options.scenario);
  const auto variant = sim::variant_named(options.variant);
  if (!scenario) {
    throw std::invalid_argument("--scenario " + options.scenario +
                                ": expected emergency_vehicle, construction_zone, school_bus or normal");
  }
  if (!variant) throw std::invalid_argument("--variant " + options.variant + ": expected indist or fewshot");
  const auto driving = sim::ego_driving_named(options.ego_driving);
  if (!driving) throw std::invalid_argument("--ego " + options.ego_driving + ": expected scripted or varied");
  const int frames = static_cast<int>(std::lround(options.duration_s * 10.0));
  for (int frame : options.preview_frames) {
    if (!options.preview.empty() && (frame < 0 || frame >= frames)) {
      throw std::invalid_argument("--preview-frames: frame " + std::to_string(frame) + " is outside 0.." +
                                  std::to_string(frames - 1) + " of a " + std::to_string(options.duration_s) +
                                  " s clip");
    }
  }
  (void)parse_size(options.size);  // refused before anything is written
  (void)parse_fields_of_view(options.fov);
  prepare_output(options);
  std::vector<Job> jobs;
  for (int i = 0; i < options.clips; ++i) {
    const sim::ClipSpec spec{*scenario, *variant, options.seed + static_cast<std::uint64_t>(i), options.duration_s,
                             *driving};
    jobs.push_back({spec, sim::clip_name(spec, i), ""});
  }
  const std::vector<sim::ClipSummary> summaries = run_jobs(jobs, options);
  print_statistics(jobs, summaries);
  if (!options.preview.empty()) {
    sim::write_preview(summaries.front().folder, options.preview_frames, options.preview);
    std::printf("preview: %s\n", options.preview.c_str());
  }
  return 0;
}

/// splits.json of the dataset (docs/architecture.md section 6).
void write_splits(const std::vector<Job>& jobs, const SimOptions& options) {
  std::vector<dataset::SplitEntry> entries;
  for (const Job& job : jobs) {
    entries.push_back({job.name, sim::category_name(job.spec), job.split});
  }
  dataset::write_splits(options.out, entries);
}

int run_dataset(const SimOptions& options) {
  const std::vector<Job> jobs = sim::dataset_preset_clips(options.preset, options.seed);
  (void)parse_size(options.size);
  (void)parse_fields_of_view(options.fov);
  const dataset::Shard shard = dataset::chosen_shard(options.shard, options.shards);
  prepare_output(options, !shard.is_whole());
  std::vector<Job> own_jobs;
  std::copy_if(jobs.begin(), jobs.end(), std::back_inserter(own_jobs),
               [&](const Job& job) { return shard.owns(job.name); });
  const auto started = std::chrono::steady_clock::now();
  const std::vector<sim::ClipSummary> summaries = run_jobs(own_jobs, options);
  if (shard.index == 0) write_splits(jobs, options);  // every shard would write the same bytes: one does
  print_statistics(own_jobs, summaries);
  std::printf("dataset %s%s: %zu clips in %.0f s\n", options.preset.c_str(),
              shard.is_whole() ? "" : (", shard " + shard.name()).c_str(), own_jobs.size(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  return 0;
}

void add_common_options(CLI::App* command, SimOptions& options) {
  command->add_option("--out", options.out, "Output folder (required)");
  command->add_option("--seed", options.seed, "First seed; the same arguments give the same bytes")
      ->capture_default_str();
  command->add_option("--size", options.size, "View size: N (square) or WxH, e.g. 384x216 for a VLM; the model uses 64")
      ->capture_default_str();
  command->add_option("--fov", options.fov,
                      "Horizontal fields of view in degrees, front,left,right,rear (default: the reference rig)");
  command->add_flag("--force", options.force, "Write into an output folder that is not empty");
  command->add_option("--threads", options.threads, "Clips rendered at once")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--dbc", options.dbc, "The ego-state DBC the can.log is encoded with")->capture_default_str();
}

}  // namespace

void write_dataset_preset(const std::string& preset, const std::string& out) {
  SimOptions options;
  options.preset = preset;
  options.out = out;
  (void)run_dataset(options);
}

void add_sim_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<SimOptions>();
  CLI::App* command = app.add_subcommand("sim", "Simulate clips: the paper's scenarios and normal driving");
  command->add_option("--scenario", options->scenario, "emergency_vehicle, construction_zone, school_bus or normal")
      ->capture_default_str();
  command->add_option("--variant", options->variant, "indist or fewshot")->capture_default_str();
  command
      ->add_option("--ego", options->ego_driving,
                   "scripted (complies late or never, as the evaluation's clips) or varied (other moments, and "
                   "stretches of braking, steering right or holding speed: the world model's drives)")
      ->capture_default_str();
  command->add_option("--clips", options->clips, "How many clips")->check(CLI::Range(1, 100000))->capture_default_str();
  command->add_option("--duration", options->duration_s, "Seconds per clip")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  command->add_option("--preview", options->preview,
                      "Also write a PNG of the first clip's four views at chosen frames");
  command->add_option("--preview-frames", options->preview_frames, "Frames for --preview (comma-separated)")
      ->delimiter(',')
      ->capture_default_str();
  add_common_options(command, *options);
  CLI::App* dataset = command->add_subcommand("dataset", "The evaluation dataset with splits.json");
  dataset->add_option("--preset", options->preset, "paper (docs/architecture.md section 9) or tiny (CI)")
      ->capture_default_str();
  add_shard_options(dataset, options->shard, options->shards,
                    "make only this shard's clips (shard 0 writes splits.json)");
  add_common_options(dataset, *options);
  command->callback([options, command, dataset, &exit_code] {
    if (dataset->parsed()) return;
    try {
      exit_code = run_scenario(*options);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "lsre sim: %s\n", error.what());
      exit_code = 2;
    }
    (void)command;
  });
  dataset->callback([options, &exit_code] {
    try {
      exit_code = run_dataset(*options);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "lsre sim dataset: %s\n", error.what());
      exit_code = 2;
    }
  });
}

}  // namespace lsre::tools
