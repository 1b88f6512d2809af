// The whole of `lsre train`, front to back: the frame cache of the
// train and val clips, normalisation statistics, stage 1 (world model) with
// checkpoints, stage 2 (classifier), calibration of the hysteresis on the
// val clips, export of one .safetensors model file, and a report (JSON) of
// what was measured. Presets size it: tiny for CI, paper for the reference model.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "lsre/models/architecture.hpp"
#include "lsre/train/calibration.hpp"
#include "lsre/train/classifier_stage.hpp"
#include "lsre/train/observed_labels.hpp"
#include "lsre/train/world_model_stage.hpp"

namespace lsre::train {

/// A rollout for V_t: K steps, discount gamma (docs/architecture.md section 4).
struct RolloutShape {
  int horizon = 50;
  float gamma = 0.97F;
};

struct TrainingOptions {
  std::string dataset;  ///< folder with splits.json and labelled clips
  /// More train clips outside the dataset (lsred's recordings, chosen by
  /// dataset::select_training_recordings): absolute or relative folders.
  std::vector<std::string> extra_train_clips;
  std::string out;  ///< the model file to write
  std::string dbc_path;
  std::string preset = "tiny";
  int threads = 2;
  std::uint64_t seed = 1;
  int batch = 16;   ///< sequences per stage-1 step
  int length = 32;  ///< frames per sequence
  std::int64_t steps = 1000;
  int checkpoint_every = 200;
  bool resume = false;
  std::string world_model_file;  ///< not empty: skip stage 1, take this model file's world model
  std::string model_name = "lsre-v1";
  std::string source_revision;
  models::ModelArchitecture architecture;
  /// The rollouts V_t may use: calibration chooses the warning's band for
  /// each and keeps the one whose warning scores best on val (events, lead,
  /// then stray warnings); its horizon K and discount go into the model file.
  std::vector<RolloutShape> rollout_shapes = {{50, 0.97F}};
  LabelReading labels;  ///< how both stages read labels.csv
  WorldModelOptions world_model;
  ClassifierOptions classifier;
  CalibrationOptions calibration;

  [[nodiscard]] std::string checkpoint_path() const { return out + ".checkpoint"; }
  [[nodiscard]] std::string report_path() const { return out + ".report.json"; }
};

/// The options of a preset (tiny, paper); throws std::invalid_argument naming the preset otherwise.
TrainingOptions preset_options(const std::string& preset);

struct TrainingObserver {
  std::function<void(std::size_t done, std::size_t total)> on_cache;
  std::function<void(std::int64_t step, std::int64_t steps, const WorldModelLosses&, double frames_per_second)> on_step;
  std::function<void(const ClassifierEpoch&)> on_epoch;
  std::function<void(const std::string&)> on_message;
};

/// Trains, writes options.out and its report, and returns the report.
nlohmann::json run_training(const TrainingOptions& options, const TrainingObserver& observer);

}  // namespace lsre::train
