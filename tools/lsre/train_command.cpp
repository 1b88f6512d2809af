// `lsre train` (see train_command.hpp).
#include "train_command.hpp"

#include "default_paths.hpp"

#include <malloc.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lsre/dataset/recordings.hpp"
#include "lsre/source_revision.hpp"
#include "lsre/train/pixel_probe.hpp"
#include "lsre/train/trainer.hpp"
#include "progress_line.hpp"

namespace lsre::tools {
namespace {

struct TrainCommandOptions {
  std::string dataset, out, preset = "tiny", dbc = default_ego_dbc();
  int threads = 2;
  std::uint64_t seed = 1;
  std::optional<std::int64_t> steps;
  std::optional<int> batch, length, epochs;
  bool resume = false;
  bool one_classifier = false;
  std::string world_model;
  std::string recordings;  // lsred's spool: its labelled recordings join the train split
  bool probe = false;
  std::string probe_split = "val";
  int probe_frame_gap = 2;
  std::optional<int> image_size, overshoot, overshoot_stride;
  std::optional<double> semantic_weight, rollout_weight, min_teacher_confidence;
  std::optional<double> false_alarm_errors, warning_false_alarm_rate;
  std::vector<double> view_weights;
  std::string labels = "observed";
};

std::string percent(const nlohmann::json& value) {
  char text[24] = "-";
  if (!value.is_null()) std::snprintf(text, sizeof(text), "%.1f %%", 100 * value.get<double>());
  return text;
}

std::string seconds(const nlohmann::json& value) {
  char text[24] = "-";
  if (!value.is_null()) std::snprintf(text, sizeof(text), "%+.2f s", value.get<double>());
  return text;
}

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
  if (const auto& own = s2["state_classifier"]; own.is_object()) {
    std::printf(
        "         the state classifier (posterior features alone): epoch %d kept; val accuracy %.1f %% / recall "
        "%.1f %% against the teacher, %.1f %% / %.1f %% against the truth\n",
        own["best_epoch"].get<int>(), 100 * own["val_against_teacher"]["accuracy"].get<double>(),
        100 * own["val_against_teacher"]["recall"].get<double>(),
        100 * own["val_against_truth"]["accuracy"].get<double>(),
        100 * own["val_against_truth"]["recall"].get<double>());
  }
  const auto& state = c["state"];
  const auto& warning = c["warning"];
  std::printf(
      "calibration: state on %s, band [%.3f, %.3f]: %.2f %% false alarms on normal drives (target %.2f %%%s), "
      "frame accuracy %.1f %%\n",
      state["signal"].get<std::string>().c_str(), state["theta_low"].get<double>(), state["theta_high"].get<double>(),
      100 * state["scores"]["normal_false_alarm_rate"].get<double>(),
      100 * state["target_false_alarm_rate"].get<double>(), state["target_met"].get<bool>() ? "" : ", NOT met",
      100 * state["scores"]["frame_accuracy"].get<double>());
  const auto& combined = warning["scores_with_state"];
  std::printf(
      "             warning on V_t (K = %d, gamma = %.2f, best of %zu), band [%.3f, %.3f]: %.2f %% false alarms on "
      "normal drives (target %.2f %%%s); with the state: event recall %s, mean lead %s\n",
      warning["horizon"].get<int>(), warning["gamma"].get<double>(), warning["rollouts_tried"].size(),
      warning["theta_low"].get<double>(), warning["theta_high"].get<double>(),
      100 * combined["normal_false_alarm_rate"].get<double>(), 100 * warning["target_false_alarm_rate"].get<double>(),
      warning["target_met"].get<bool>() ? "" : ", NOT met", percent(combined["event_recall"]).c_str(),
      seconds(combined["mean_lead_s"]).c_str());
  std::printf(
      "\n| val category | frames | accuracy (g) | recall (g) | accuracy (state) | false alarms (state / warning) | "
      "event recall | mean lead |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const auto& [category, scores] : report["val_by_category"].items()) {
    const auto& m = scores["margin"];
    const auto& st = scores["state"];
    const auto& both = scores["state_or_warning"];
    const bool normal = category.rfind("normal", 0) == 0;
    const std::string alarms =
        normal ? percent(st["normal_false_alarm_rate"]) + " / " + percent(both["normal_false_alarm_rate"])
               : percent(st["stray_share"]) + " / " + percent(both["stray_share"]) + " (stray)";
    std::printf("| %s | %lld | %.1f %% | %.1f %% | %s | %s | %s | %s |\n", category.c_str(),
                m["frames"].get<long long>(), 100 * m["accuracy"].get<double>(), 100 * m["recall"].get<double>(),
                normal ? "-" : percent(st["frame_accuracy"]).c_str(), alarms.c_str(),
                percent(both["event_recall"]).c_str(), seconds(both["mean_lead_s"]).c_str());
  }
  std::printf("\ntotal %.0f s; report %s.report.json\n", report["total_seconds"].get<double>(),
              report["model"].get<std::string>().c_str());
}

void print_probe(const nlohmann::json& report) {
  std::printf("\npixel probe on %s (%d px):", report["dataset"].get<std::string>().c_str(),
              report["image_size"].get<int>());
  for (const auto& view : report["rig"]) {
    std::printf(" %s %.0f deg", view["view"].get<std::string>().c_str(), view["horizontal_fov_deg"].get<double>());
  }
  std::printf("; %zu training frames, %d epochs, frames t and t - %d\n\n", report["train_frames"].get<std::size_t>(),
              report["epochs"].get<int>(), report["frame_gap"].get<int>());
  std::printf("| %s category | frames | accuracy | recall | false alarms | Always-Safe |\n|---|---|---|---|---|---|\n",
              report["scored_split"].get<std::string>().c_str());
  for (const auto& [category, s] : report["against_truth"].items()) {
    std::printf("| %s | %lld | %s | %s | %s | %s |\n", category.c_str(), s["frames"].get<long long>(),
                percent(s["accuracy"]).c_str(), percent(s["recall"]).c_str(), percent(s["false_alarm_rate"]).c_str(),
                percent(s["always_safe_accuracy"]).c_str());
  }
}

/// A progress line for the frame cache's decoding, made on its first call.
std::function<void(std::size_t, std::size_t)> cache_progress_line(std::unique_ptr<ProgressLine>& line) {
  return [&line](std::size_t done, std::size_t total) {
    if (!line) line = std::make_unique<ProgressLine>("frame cache", static_cast<double>(total), "frames");
    if (done < total) {
      line->update(static_cast<double>(done), "decoding PNGs");
    } else {
      line->finish("decoded");
    }
  };
}

/// `lsre train --probe`: the supervised pixel probe instead of a model.

/// --recordings: the spool's recordings training can use, and why the others are left out.
std::vector<std::string> recordings_for_training(const TrainCommandOptions& command) {
  const dataset::RecordingSelection selection = dataset::select_training_recordings(command.recordings, command.dbc);
  for (const dataset::RecordingSelection::Skipped& skipped : selection.skipped) {
    std::fprintf(stderr, "lsre train: recording %s left out: %s\n", skipped.folder.c_str(), skipped.reason.c_str());
  }
  std::fprintf(stderr, "lsre train: %zu recordings (%ld frames, %ld with a teacher label) join the train split\n",
               selection.taken.size(), selection.taken_frames, selection.labelled_frames);
  return selection.taken;
}

int run_probe(const TrainCommandOptions& command) {
  train::ProbeOptions options;
  options.dataset = command.dataset;
  options.dbc_path = command.dbc;
  options.threads = command.threads;
  options.seed = command.seed;
  if (command.epochs) options.epochs = *command.epochs;
  if (command.batch) options.batch = *command.batch;
  if (command.image_size) options.architecture.image_size = *command.image_size;
  options.scored_split = command.probe_split;
  options.frame_gap = command.probe_frame_gap;
  std::unique_ptr<ProgressLine> cache_progress, progress;
  train::ProbeObserver observer;
  observer.on_cache = cache_progress_line(cache_progress);
  observer.on_progress = [&](int epoch, int epochs, std::int64_t done, std::int64_t per_epoch, double loss) {
    if (!progress)
      progress = std::make_unique<ProgressLine>("probe", static_cast<double>(epochs * per_epoch), "frames");
    char detail[96];
    std::snprintf(detail, sizeof(detail), "epoch %d/%d loss %.4f", epoch, epochs, loss);
    const double total = static_cast<double>((epoch - 1) * per_epoch + done);
    if (epoch == epochs && done == per_epoch) {
      progress->finish(detail);
    } else {
      progress->update(total, detail);
    }
  };
  const nlohmann::json report = train::run_probe(options, observer);
  print_probe(report);
  if (!command.out.empty()) {
    std::ofstream file(command.out);
    file << report.dump(2) << "\n";
    file.close();
    if (!file) throw std::runtime_error(command.out + ": write failed");
    std::printf("\nreport %s\n", command.out.c_str());
  }
  return 0;
}

int run_train(const TrainCommandOptions& command) {
  // Every stage-1 step allocates and frees about 2 GB of activations. From
  // mmap, each step would fault all those pages in again (a third of the
  // step); from the heap, kept after the first step, it reuses them.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, -1);
  if (command.probe) return run_probe(command);
  if (command.out.empty()) throw std::invalid_argument("--out: the model file to write is required");
  train::TrainingOptions options = train::preset_options(command.preset);
  options.dataset = command.dataset;
  options.out = command.out;
  options.dbc_path = command.dbc;
  options.threads = command.threads;
  options.seed = command.seed;
  options.resume = command.resume;
  options.world_model_file = command.world_model;
  if (!command.recordings.empty()) options.extra_train_clips = recordings_for_training(command);
  options.source_revision = LSRE_SOURCE_REVISION;
  if (command.steps) options.steps = *command.steps;
  if (command.batch) options.batch = *command.batch;
  if (command.length) options.length = *command.length;
  if (command.epochs) options.classifier.epochs = *command.epochs;
  if (command.rollout_weight) options.classifier.rollout_weight = static_cast<float>(*command.rollout_weight);
  if (command.image_size) options.architecture.image_size = *command.image_size;
  if (command.semantic_weight) options.world_model.semantic_weight = *command.semantic_weight;
  if (command.overshoot) options.world_model.overshoot = *command.overshoot;
  if (command.overshoot_stride) options.world_model.overshoot_stride = *command.overshoot_stride;
  if (!command.view_weights.empty()) options.world_model.view_weights = command.view_weights;
  if (command.false_alarm_errors) options.calibration.false_alarm_standard_errors = *command.false_alarm_errors;
  if (command.warning_false_alarm_rate) {
    options.calibration.warning_false_alarm_rate = *command.warning_false_alarm_rate;
  }
  if (command.one_classifier) options.architecture.state_classifier = false;
  options.labels.holding = command.labels == "held" ? train::LabelHolding::held : train::LabelHolding::observed;
  if (command.min_teacher_confidence) {
    options.labels.min_confidence = static_cast<float>(*command.min_teacher_confidence);
  }
  if (const std::string problem = options.architecture.problem(); !problem.empty()) {
    throw std::invalid_argument("--image-size: " + problem);
  }

  std::unique_ptr<ProgressLine> cache_progress, step_progress;
  std::int64_t first_step = -1;
  train::TrainingObserver observer;
  observer.on_cache = cache_progress_line(cache_progress);
  observer.on_step = [&](std::int64_t step, std::int64_t steps, const train::WorldModelLosses& losses, double fps) {
    if (!step_progress) {
      first_step = step - 1;
      step_progress = std::make_unique<ProgressLine>("stage 1", static_cast<double>(steps - first_step), "steps");
    }
    char detail[160];
    std::snprintf(detail, sizeof(detail),
                  "step %lld loss %.1f (rec %.1f ego %.3f kl %.2f sem %.3f over %.3f) %.0f frames/s",
                  static_cast<long long>(step), losses.total, losses.reconstruction, losses.ego, losses.kl,
                  losses.semantic, losses.overshoot, fps);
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
  command->add_option("--recordings", options->recordings,
                      "lsred's recorder spool: its labelled recordings join the train split (val stays the dataset's)");
  command->add_option("--out", options->out,
                      "The model file to write (.safetensors); with --probe, where to write its report (JSON)");
  command->add_flag("--probe", options->probe,
                    "Train the pixel probe instead (a supervised CNN on the labels): can this rig's pixels tell the "
                    "hazards? Prints accuracy per category of --probe-split");
  command
      ->add_option("--probe-split", options->probe_split,
                   "The split the probe is scored on: val, or test of a development dataset (another --seed)")
      ->check(CLI::IsMember({"val", "test"}))
      ->capture_default_str();
  command
      ->add_option("--probe-frame-gap", options->probe_frame_gap,
                   "The probe's second frame is t minus this (0: frame t alone, no motion or flashing to see)")
      ->check(CLI::Range(0, 50))
      ->capture_default_str();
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
  command
      ->add_option("--rollout-weight", options->rollout_weight,
                   "Stage 2: what the rollout's features weigh together in V_t's classifier, the posterior "
                   "features weighing 1 (overrides the preset)")
      ->check(CLI::Range(0.01, 1000.0));
  command->add_option("--image-size", options->image_size, "Side of the model's square views (default 64)")
      ->check(CLI::Range(16, 512));
  command
      ->add_option("--semantic-weight", options->semantic_weight,
                   "Weight of the semantic head in stage 1 (overrides the preset; 0: the paper's stage 1)")
      ->check(CLI::Range(0.0, 1000.0));
  command
      ->add_option("--overshoot", options->overshoot,
                   "Open-loop prior steps the semantic head learns on (overrides the preset)")
      ->check(CLI::Range(0, 1000));
  command
      ->add_option("--overshoot-stride", options->overshoot_stride,
                   "Overshoot from one frame in this many of each sequence (overrides the preset)")
      ->check(CLI::Range(1, 1000));
  command
      ->add_option("--view-weights", options->view_weights,
                   "Reconstruction weight of each view in the model's order, e.g. 1,0.3,0.3,1")
      ->delimiter(',')
      ->expected(4);
  command
      ->add_option("--labels", options->labels,
                   "observed: key frames and frames between agreeing ones; held: labels.csv as written, each key "
                   "frame's judgement held over the frames after it (the ablation)")
      ->check(CLI::IsMember({"observed", "held"}))
      ->capture_default_str();
  command
      ->add_option("--min-teacher-confidence", options->min_teacher_confidence,
                   "Both stages read a judgement the teacher gave with less confidence than this as no answer "
                   "(overrides the preset; 0: every judgement)")
      ->check(CLI::Range(0.0, 1.0));
  command
      ->add_option("--false-alarm-errors", options->false_alarm_errors,
                   "Calibration: the false-alarm targets hold for the val rate plus this many standard errors of it "
                   "across the normal drives (overrides the preset; 0: the val rate alone)")
      ->check(CLI::Range(0.0, 10.0));
  command
      ->add_option("--warning-false-alarm-rate", options->warning_false_alarm_rate,
                   "Calibration: the share of the normal val drives' frames the early warning may flag, e.g. 0.02 "
                   "(overrides the preset)")
      ->check(CLI::Range(0.0, 0.5));
  command->add_flag("--one-classifier", options->one_classifier,
                    "One classifier for the risk state and V_t's rollout (the paper's design; the ablation) instead "
                    "of a state classifier learnt on the filter's posterior features alone beside it");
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
