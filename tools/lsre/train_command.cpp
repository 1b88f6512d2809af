// `lsre train` (see train_command.hpp).
#include "train_command.hpp"

#include <malloc.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "lsre/train/trainer.hpp"
#include "progress_line.hpp"

namespace lsre::tools {
namespace {

struct TrainCommandOptions {
  std::string dataset, out, preset = "tiny", dbc = LSRE_CONFIG_DIR "/ego.dbc";
  int threads = 2;
  std::uint64_t seed = 1;
  std::optional<std::int64_t> steps;
  std::optional<int> batch, length, epochs;
  bool resume = false;
  std::string world_model;
};

void print_summary(const nlohmann::json& report) {
  const auto& s1 = report["stage1"];
  const auto& s2 = report["stage2"];
  const auto& c = report["calibration"];
  std::printf("\nmodel %s (data %s)\n", report["model"].get<std::string>().c_str(),
              report["data_hash"].get<std::string>().c_str());
  if (!report["world_model_from"].is_null()) {
    std::printf("stage 1: skipped, world model of %s\n", report["world_model_from"].get<std::string>().c_str());
  } else {
    std::printf(
        "stage 1: %lld steps, %.0f frames/s, %.0f s; loss %.1f -> %.1f (reconstruction %.1f, ego %.3f, KL %.2f)\n",
        s1["steps"].get<long long>(), s1["frames_per_second"].get<double>(), s1["seconds"].get<double>(),
        s1["first_loss"].get<double>(), s1["last_loss"].get<double>(), s1["last_reconstruction"].get<double>(),
        s1["last_ego"].get<double>(), s1["last_kl"].get<double>());
  }
  std::printf(
      "stage 2: epoch %d kept; val accuracy %.1f %% / recall %.1f %% against the teacher, %.1f %% / %.1f %% "
      "against the truth (Always-Safe %.1f %%)\n",
      s2["best_epoch"].get<int>(), 100 * s2["val_against_teacher"]["accuracy"].get<double>(),
      100 * s2["val_against_teacher"]["recall"].get<double>(), 100 * s2["val_against_truth"]["accuracy"].get<double>(),
      100 * s2["val_against_truth"]["recall"].get<double>(),
      100 * s2["val_always_safe_accuracy_against_truth"].get<double>());
  std::printf(
      "calibration: signal %s, theta_low %.3f, theta_high %.3f: false alarms %.2f %% (target %.2f %%%s), "
      "event recall %.1f %%, frame accuracy %.1f %%\n",
      c["signal"].get<std::string>().c_str(), c["theta_low"].get<double>(), c["theta_high"].get<double>(),
      100 * c["false_alarm_rate"].get<double>(), 100 * c["target_false_alarm_rate"].get<double>(),
      c["target_met"].get<bool>() ? "" : ", NOT met", 100 * c["event_recall"].get<double>(),
      100 * c["frame_accuracy"].get<double>());
  std::printf(
      "\n| val category | frames | accuracy (g) | recall (g) | accuracy (state) | false alarms | event recall |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const auto& [category, scores] : report["val_by_category"].items()) {
    const auto& m = scores["margin"];
    const auto& h = scores["hysteresis"];
    char event_recall[16] = "no events";
    if (!h["event_recall"].is_null())
      std::snprintf(event_recall, sizeof(event_recall), "%.1f %%", 100 * h["event_recall"].get<double>());
    std::printf("| %s | %lld | %.1f %% | %.1f %% | %.1f %% | %.2f %% | %s |\n", category.c_str(),
                m["frames"].get<long long>(), 100 * m["accuracy"].get<double>(), 100 * m["recall"].get<double>(),
                100 * h["frame_accuracy"].get<double>(), 100 * h["false_alarm_rate"].get<double>(), event_recall);
  }
  std::printf("\ntotal %.0f s; report %s.report.json\n", report["total_seconds"].get<double>(),
              report["model"].get<std::string>().c_str());
}

int run_train(const TrainCommandOptions& command) {
  // Every stage-1 step allocates and frees about 2 GB of activations. From
  // mmap, each step would fault all those pages in again (a third of the
  // step); from the heap, kept after the first step, it reuses them.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, -1);
  train::TrainingOptions options = train::preset_options(command.preset);
  options.dataset = command.dataset;
  options.out = command.out;
  options.dbc_path = command.dbc;
  options.threads = command.threads;
  options.seed = command.seed;
  options.resume = command.resume;
  options.world_model_file = command.world_model;
  options.source_revision = LSRE_SOURCE_REVISION;
  if (command.steps) options.steps = *command.steps;
  if (command.batch) options.batch = *command.batch;
  if (command.length) options.length = *command.length;
  if (command.epochs) options.classifier.epochs = *command.epochs;

  std::unique_ptr<ProgressLine> cache_progress, step_progress;
  std::int64_t first_step = -1;
  train::TrainingObserver observer;
  observer.on_cache = [&](std::size_t done, std::size_t total) {
    if (!cache_progress)
      cache_progress = std::make_unique<ProgressLine>("frame cache", static_cast<double>(total), "frames");
    if (done < total) {
      cache_progress->update(static_cast<double>(done), "decoding PNGs");
    } else {
      cache_progress->finish("decoded");
    }
  };
  observer.on_step = [&](std::int64_t step, std::int64_t steps, const train::WorldModelLosses& losses, double fps) {
    if (!step_progress) {
      first_step = step - 1;
      step_progress = std::make_unique<ProgressLine>("stage 1", static_cast<double>(steps - first_step), "steps");
    }
    char detail[160];
    std::snprintf(detail, sizeof(detail), "step %lld loss %.1f (rec %.1f ego %.3f kl %.2f) %.0f frames/s",
                  static_cast<long long>(step), losses.total, losses.reconstruction, losses.ego, losses.kl, fps);
    if (step < steps) {
      step_progress->update(static_cast<double>(step - first_step), detail);
    } else {
      step_progress->finish(detail);
    }
  };
  observer.on_epoch = [](const train::ClassifierEpoch& epoch) {
    std::fprintf(stderr,
                 "stage 2 epoch %2d: hinge %.4f; val accuracy %.1f %% recall %.1f %% (teacher), %.1f %% / %.1f %% "
                 "(truth)\n",
                 epoch.epoch, epoch.loss, 100 * epoch.against_teacher.accuracy, 100 * epoch.against_teacher.recall,
                 100 * epoch.against_truth.accuracy, 100 * epoch.against_truth.recall);
  };
  observer.on_message = [](const std::string& message) { std::fprintf(stderr, "%s\n", message.c_str()); };
  print_summary(train::run_training(options, observer));
  return 0;
}

}  // namespace

void add_train_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<TrainCommandOptions>();
  CLI::App* command = app.add_subcommand("train", "Train the world model and the classifier into a model file");
  command->add_option("--dataset", options->dataset, "Labelled dataset (splits.json; run lsre label first)")
      ->required();
  command->add_option("--out", options->out, "The model file to write (.safetensors)")->required();
  command->add_option("--preset", options->preset, "tiny (CI, about a minute) or paper (the reference model)")
      ->check(CLI::IsMember({"tiny", "paper"}))
      ->capture_default_str();
  command->add_option("--threads", options->threads, "Compute threads")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--seed", options->seed, "Seed: the same seed on the same machine repeats the run")
      ->capture_default_str();
  command->add_option("--steps", options->steps, "Stage-1 steps (overrides the preset)")
      ->check(CLI::Range(1, 10000000));
  command->add_option("--batch", options->batch, "Sequences per stage-1 step (overrides the preset)")
      ->check(CLI::Range(1, 1024));
  command->add_option("--length", options->length, "Frames per sequence (overrides the preset)")
      ->check(CLI::Range(2, 1000));
  command->add_option("--epochs", options->epochs, "Stage-2 epochs (overrides the preset)")
      ->check(CLI::Range(1, 10000));
  command->add_flag("--resume", options->resume, "Continue from <out>.checkpoint when it is there");
  command
      ->add_option("--world-model", options->world_model,
                   "Skip stage 1: take the world model of this model file, train a new classifier and recalibrate")
      ->check(CLI::ExistingFile);
  command->add_option("--dbc", options->dbc, "The ego-state DBC of the clips' can.log")->capture_default_str();
  command->callback([options, &exit_code] {
    try {
      exit_code = run_train(*options);
    } catch (const c10::Error& error) {
      std::fprintf(stderr, "lsre train: %s\n", error.what_without_backtrace());
      exit_code = 2;
    } catch (const std::exception& error) {
      std::fprintf(stderr, "lsre train: %s\n", error.what());
      exit_code = 2;
    }
  });
}

}  // namespace lsre::tools
