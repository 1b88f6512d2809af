// run_training (see trainer.hpp).
#include "lsre/train/trainer.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>

#include "lsre/dataset/splits.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/models/torch/world_model.hpp"
#include "lsre/train/frame_cache.hpp"
#include "lsre/train/latent_filter.hpp"
#include "lsre/train/observed_labels.hpp"
#include "lsre/train/sequence_loader.hpp"

namespace lsre::train {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using models::torch_reference::WorldModel;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

/// What a checkpoint must agree on to be resumed. Not the step count: a
/// finished run can be resumed with more steps.
std::string fingerprint_of(const TrainingOptions& o, const std::string& data_hash) {
  std::string weights;
  for (const double w : o.world_model.view_weights) {
    weights += ' ';
    weights += std::to_string(w);  // appended: GCC 12 at -O3 misreads " " + a temporary as an overlapping copy
  }
  return data_hash + "/seed " + std::to_string(o.seed) + "/" + std::to_string(o.batch) + "x" +
         std::to_string(o.length) + "/decoder " + std::to_string(o.world_model.decoder_side) + "/views" + weights +
         "/semantic " + std::to_string(o.world_model.semantic_weight) + " overshoot " +
         std::to_string(o.world_model.overshoot) + " every " + std::to_string(o.world_model.overshoot_stride) +
         (o.labels.holding == LabelHolding::held ? "/labels held" : "") +
         (o.labels.min_confidence > 0.0F ? "/confidence " + std::to_string(o.labels.min_confidence) : "");
}

void save_checkpoint(const TrainingOptions& options, const std::string& fingerprint, std::int64_t step,
                     WorldModelStage& stage) {
  torch::serialize::OutputArchive archive, stage_archive;
  archive.write("fingerprint", c10::IValue(fingerprint));
  archive.write("step", torch::tensor(static_cast<std::int64_t>(step)));
  archive.write("torch_rng", at::detail::getDefaultCPUGenerator().get_state());
  stage.save(stage_archive);
  archive.write("stage1", stage_archive);
  const std::string partial = options.checkpoint_path() + ".partial";
  archive.save_to(partial);
  fs::rename(partial, options.checkpoint_path());
}

std::int64_t load_checkpoint(const TrainingOptions& options, const std::string& fingerprint, WorldModelStage& stage) {
  torch::serialize::InputArchive archive, stage_archive;
  archive.load_from(options.checkpoint_path());
  c10::IValue saved;
  archive.read("fingerprint", saved);
  if (saved.toStringRef() != fingerprint) {
    throw std::runtime_error(options.checkpoint_path() + ": made for another dataset or other options (" +
                             saved.toStringRef() + ", now " + fingerprint + "); remove it or drop --resume");
  }
  torch::Tensor step, rng;
  archive.read("step", step);
  archive.read("torch_rng", rng);
  archive.read("stage1", stage_archive);
  stage.load(stage_archive);
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  generator.set_state(rng);
  return step.item<std::int64_t>();
}

float signed_label(const std::optional<bool>& unsafe) { return unsafe ? (*unsafe ? -1.0F : 1.0F) : 0.0F; }

struct ClipResults {
  std::vector<ClipLatents> latents;
  LabelledFeatures features;            ///< posterior features, then the rollout's
  LabelledFeatures posterior_features;  ///< the posterior features alone (the state classifier's)
};

/// Whole-clip features of `clips` with their observed labels and the truth;
/// with `rollout_steps`, also the rollout's prior features k steps ahead,
/// labelled with frame t + k's labels, weighing together `rollout_weight`
/// times the posterior features.
ClipResults filter_clips(WorldModel& model, const TrainingOptions& options, const FrameCache& cache,
                         const std::vector<std::size_t>& clips, const models::Normalisation& normalisation,
                         const std::vector<int>& rollout_steps) {
  ClipResults results;
  std::vector<torch::Tensor> features, teacher, truth, weight;
  std::vector<torch::Tensor> posterior_features, posterior_teacher, posterior_truth, posterior_weight;
  const auto prior_weight =
      rollout_steps.empty() ? 0.0F : options.classifier.rollout_weight / static_cast<float>(rollout_steps.size());
  std::vector<ClipGroup> groups;
  for (const std::size_t index : clips) {
    groups.push_back({cache.clips()[index].meta.category, cache.clips()[index].meta.variant});
  }
  const std::vector<float> clip_weights = variant_balanced_weights(groups, options.classifier.variant_balance);
  for (std::size_t c = 0; c < clips.size(); ++c) {
    const CachedClip& clip = cache.clips()[clips[c]];
    const float clip_weight = clip_weights[c];
    results.latents.push_back(filter_clip(model, options.architecture, cache, clip, normalisation));
    std::vector<float> t, g;
    for (const std::optional<bool>& label : training_labels(clip.labels, options.labels)) {
      t.push_back(signed_label(label));
    }
    for (const dataset::FrameLabel& label : clip.labels) g.push_back(signed_label(label.gt_unsafe));
    const torch::Tensor observed = torch::tensor(t);
    const torch::Tensor ground = torch::tensor(g);
    features.push_back(results.latents.back().feature);
    teacher.push_back(observed);
    truth.push_back(ground);
    weight.push_back(torch::full({observed.size(0)}, clip_weight));
    posterior_features.push_back(features.back());
    posterior_teacher.push_back(observed);
    posterior_truth.push_back(ground);
    posterior_weight.push_back(weight.back());
    const std::vector<torch::Tensor> ahead =
        rollout_features(model, options.architecture, results.latents.back(), rollout_steps);
    for (std::size_t i = 0; i < ahead.size(); ++i) {
      const std::int64_t k = rollout_steps[i];
      features.push_back(ahead[i]);
      teacher.push_back(observed.slice(0, k));
      truth.push_back(ground.slice(0, k));
      weight.push_back(torch::full({ahead[i].size(0)}, prior_weight * clip_weight));
    }
  }
  results.features = {torch::cat(features), torch::cat(teacher), torch::cat(truth), torch::cat(weight)};
  results.posterior_features = {torch::cat(posterior_features), torch::cat(posterior_teacher),
                                torch::cat(posterior_truth), torch::cat(posterior_weight)};
  return results;
}

nlohmann::json scores_json(const DetectionScores& s) {
  return {{"accuracy", s.accuracy}, {"recall", s.recall}, {"frames", s.frames}};
}

nlohmann::json outputs_json(const OutputScores& s) {
  return {{"normal_false_alarm_rate", s.normal_false_alarm_rate},
          {"normal_false_alarm_standard_error", s.normal_false_alarm_error},
          {"frame_accuracy", s.frame_accuracy},
          {"events", s.events},
          {"event_recall", s.events > 0 ? nlohmann::json(s.event_recall) : nlohmann::json(nullptr)},
          {"mean_lead_s", s.events > 0 ? nlohmann::json(s.mean_lead_s) : nlohmann::json(nullptr)},
          {"stray_share", s.stray_share}};
}

struct Stage1Result {
  std::vector<WorldModelLosses> history;  ///< this run's steps
  double seconds = 0.0;
  double frames_per_second = 0.0;
};

/// The clips training reads, as the frame cache indexes them: the train split
/// (the dataset's, then the extra ones by absolute path: the cache joins each
/// name to the dataset folder), the unlabelled drives, then the val split.
struct TrainingClips {
  std::vector<std::string> names;
  std::vector<std::size_t> train, unlabelled, val;  ///< indices into names
};

/// Share of the observed labels of `clips` that are unsafe (0 when none is labelled).
double unsafe_share(const FrameCache& cache, const std::vector<std::size_t>& clips, const LabelReading& reading) {
  double labelled = 0.0, unsafe = 0.0;
  for (const std::size_t index : clips) {
    for (const std::optional<bool>& label : training_labels(cache.clips()[index].labels, reading)) {
      labelled += label ? 1.0 : 0.0;
      unsafe += label && *label ? 1.0 : 0.0;
    }
  }
  return labelled > 0.0 ? unsafe / labelled : 0.0;
}

Stage1Result run_stage1(WorldModel& model, const TrainingOptions& options, const FrameCache& cache,
                        const TrainingClips& clips, const models::Normalisation& normalisation,
                        const TrainingObserver& observer) {
  const std::string fingerprint = fingerprint_of(options, cache.data_hash());
  WorldModelStage stage(model, options.architecture, options.world_model,
                        unsafe_share(cache, clips.train, options.labels));
  std::int64_t step = 0;
  if (options.resume && fs::exists(options.checkpoint_path())) {
    step = load_checkpoint(options, fingerprint, stage);
    if (step > options.steps) {
      throw std::runtime_error(options.checkpoint_path() + ": is at step " + std::to_string(step) +
                               ", beyond --steps " + std::to_string(options.steps));
    }
    observer.on_message("resumed from " + options.checkpoint_path() + " at step " + std::to_string(step));
  }
  const auto started = Clock::now();
  const std::int64_t first_step = step;
  const double frames_per_step = static_cast<double>(options.batch) * options.length;
  Stage1Result result;
  SequenceLoader loader(cache, clips.train, clips.unlabelled, normalisation, options.labels, options.batch,
                        options.length, options.world_model.semantic_weight > 0.0 ? options.world_model.overshoot : 0,
                        options.seed, static_cast<std::uint64_t>(step));
  while (step < options.steps) {
    const SequenceBatch batch = loader.next();
    result.history.push_back(stage.train_step(batch, step));
    ++step;
    result.seconds = seconds_since(started);
    result.frames_per_second = frames_per_step * static_cast<double>(step - first_step) / result.seconds;
    observer.on_step(step, options.steps, result.history.back(), result.frames_per_second);
    if (step % options.checkpoint_every == 0 || step == options.steps)
      save_checkpoint(options, fingerprint, step, stage);
  }
  return result;
}

/// Loads the world model (encoder and RSSM) of an existing model file for a
/// new stage 2 and calibration. Returns the normalisation the world model was
/// trained with.
models::Normalisation reuse_world_model(WorldModel& model, const TrainingOptions& options) {
  const models::Model source = models::load_model(options.world_model_file);
  // Whether it had a state classifier does not matter: only the world model is taken.
  models::ModelArchitecture source_architecture = source.metadata.architecture;
  source_architecture.state_classifier = options.architecture.state_classifier;
  if (models::metadata_to_json(models::ModelMetadata::with_identity_normalisation(source_architecture)) !=
      models::metadata_to_json(models::ModelMetadata::with_identity_normalisation(options.architecture))) {
    throw std::runtime_error(options.world_model_file + ": its architecture is not the one being trained");
  }
  // The classifiers keep the weights `model` was initialised with from the
  // seed, as in a full run, so that both give the same stage 2.
  models::Model merged = models::torch_reference::export_weights(
      model, models::ModelMetadata::with_identity_normalisation(options.architecture));
  for (const auto& [name, tensor] : source.tensors) {
    if (!name.starts_with("classifier.") && !name.starts_with("state_classifier.")) merged.tensors.at(name) = tensor;
  }
  models::torch_reference::load_weights(model, merged);
  use_channels_last(*model->encoder);
  return source.metadata.normalisation;
}

struct RolloutChoice {
  RolloutShape shape;
  Calibration calibration;
  nlohmann::json tried = nlohmann::json::array();  ///< each shape's warning on val
};

/// Calibrates the state once, then the warning on V_t of each rollout shape
/// (from the val clips' rollout margins); keeps the shape whose warning is
/// better_warning() than the others'. Leaves the chosen V_t in `signals`.
RolloutChoice choose_rollout(std::vector<ClipSignals>& signals, const std::vector<torch::Tensor>& rollout_margins,
                             const std::vector<RolloutShape>& shapes, const CalibrationOptions& options) {
  if (shapes.empty()) throw std::invalid_argument("training options: no rollout shape for V_t to calibrate");
  const auto fill_values = [&](const RolloutShape& shape) {
    for (std::size_t i = 0; i < signals.size(); ++i) {
      const torch::Tensor v = rollout_values(rollout_margins[i], shape.horizon, shape.gamma);
      signals[i].value.assign(v.data_ptr<float>(), v.data_ptr<float>() + v.numel());
    }
  };
  RolloutChoice choice;
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    fill_values(shapes[s]);
    Calibration calibration = s == 0 ? calibrate(signals, options) : choice.calibration;
    if (s > 0) calibrate_warning(signals, calibration, options);
    choice.tried.push_back({{"horizon", shapes[s].horizon},
                            {"gamma", shapes[s].gamma},
                            {"target_met", calibration.warning_target_met},
                            {"scores_with_state", outputs_json(calibration.combined)}});
    if (s == 0 || better_warning(calibration, choice.calibration, options)) {
      choice.shape = shapes[s];
      choice.calibration = calibration;
    }
  }
  fill_values(choice.shape);
  return choice;
}

/// What recentre() subtracted from each classifier's output.
struct OutputShifts {
  float state = 0.0F;    ///< from the risk state's classifier
  float warning = 0.0F;  ///< from the rollout's (the same classifier without a state classifier)
};

/// Shifts the classifiers' outputs so that each band sits around zero:
/// decisions stay the same (the state signal and V_t are weighted means of
/// their g, so they shift with it, and the bands move alike), but g_t < 0
/// means unsafe again and the risk r_t = (delta - signal) / 2 delta is 0.5 at
/// the state band's centre. With one classifier both follow the state's band;
/// with a state classifier, V_t's classifier centres the warning's band.
OutputShifts recentre(WorldModel& model, const models::ModelArchitecture& a, Calibration& calibration,
                      std::vector<ClipSignals>& signals) {
  const auto centre_of = [](const models::HysteresisBand& band) { return 0.5F * (band.theta_low + band.theta_high); };
  const auto shift = [](models::HysteresisBand& band, float by) {
    band.theta_low -= by;
    band.theta_high -= by;
  };
  OutputShifts shifts;
  shifts.state = centre_of(calibration.state_band);
  shifts.warning = model->state_classifier ? centre_of(calibration.warning_band) : shifts.state;
  torch::NoGradGuard no_grad;
  const std::string last_bias = "layer" + std::to_string(a.classifier_hidden.size() + 1) + ".bias";
  model->classifier->named_parameters()[last_bias].sub_(shifts.warning);
  if (model->state_classifier) model->state_classifier->named_parameters()[last_bias].sub_(shifts.state);
  shift(calibration.state_band, shifts.state);
  shift(calibration.warning_band, shifts.warning);
  for (ClipSignals& clip : signals) {
    for (float& g : clip.margin) g -= shifts.state;
    for (float& v : clip.value) v -= shifts.warning;
  }
  return shifts;
}

/// Each view's horizontal field of view, in the model's view order, from the
/// clips' meta.json; refused when the clips were recorded with other rigs.
std::vector<float> rig_of(const FrameCache& cache, const models::ModelArchitecture& a) {
  std::vector<float> rig;
  for (const CachedClip& clip : cache.clips()) {
    std::vector<float> fov;
    for (const std::string& view : a.views) {
      const auto at = std::find(clip.meta.views.begin(), clip.meta.views.end(), view) - clip.meta.views.begin();
      fov.push_back(static_cast<float>(clip.meta.horizontal_fov_deg[static_cast<std::size_t>(at)]));
    }
    if (std::find(fov.begin(), fov.end(), 0.0F) != fov.end()) {
      throw std::runtime_error(clip.meta.folder +
                               "/meta.json: a camera has no horizontal_fov_deg; add each camera's horizontal field "
                               "of view in degrees (the model file records the rig it was trained for)");
    }
    if (rig.empty()) rig = fov;
    for (std::size_t v = 0; v < fov.size(); ++v) {
      if (std::abs(fov[v] - rig[v]) > 0.01F) {
        throw std::runtime_error(clip.meta.folder + "/meta.json: the " + a.views[v] + " camera's field of view is " +
                                 std::to_string(fov[v]) + " degrees, other clips' " + std::to_string(rig[v]) +
                                 "; train on clips of one rig");
      }
    }
  }
  return rig;
}

}  // namespace

TrainingOptions preset_options(const std::string& preset) {
  TrainingOptions options;
  options.preset = preset;
  if (preset == "tiny") {
    options.batch = 8;
    options.length = 16;
    options.steps = 150;
    options.checkpoint_every = 50;
    options.classifier.epochs = 30;
    options.calibration.minimum_normal_drives = 2;
    options.world_model.semantic_weight = 100.0;
    options.world_model.overshoot = 8;
    options.architecture.state_classifier = true;
  } else if (preset == "paper") {
    options.batch = 16;
    options.length = 32;
    options.steps = 2200;
    options.checkpoint_every = 250;
    options.classifier.epochs = 40;
    options.world_model.semantic_weight = 100.0;
    options.world_model.overshoot = 20;
    options.architecture.state_classifier = true;
    options.world_model.view_weights = {1.0, 0.3, 0.3, 1.0};
    options.calibration.false_alarm_standard_errors = 1.0;
    options.classifier.variant_balance = 1.0;
    options.classifier.rollout_weight = 10.0F;
    options.rollout_shapes.clear();
    for (const int horizon : {10, 20, 30, 50}) {
      for (const float gamma : {0.9F, 0.95F, 0.97F, 1.0F}) options.rollout_shapes.push_back({horizon, gamma});
    }
  } else {
    throw std::invalid_argument("--preset " + preset + ": expected tiny or paper");
  }
  return options;
}

namespace {

TrainingClips training_clips(const TrainingOptions& options) {
  const dataset::DatasetSplits splits = dataset::load_splits(options.dataset);
  if (splits.all.train.empty()) throw std::runtime_error(options.dataset + "/splits.json: the train split is empty");
  if (splits.all.val.empty()) throw std::runtime_error(options.dataset + "/splits.json: the val split is empty");
  TrainingClips clips;
  clips.names = splits.all.train;
  for (const std::string& extra : options.extra_train_clips) clips.names.push_back(fs::absolute(extra).string());
  const std::size_t train_count = clips.names.size();
  clips.names.insert(clips.names.end(), splits.all.unlabelled.begin(), splits.all.unlabelled.end());
  const std::size_t unlabelled_end = clips.names.size();
  clips.names.insert(clips.names.end(), splits.all.val.begin(), splits.all.val.end());
  for (std::size_t i = 0; i < clips.names.size(); ++i) {
    (i < train_count ? clips.train : i < unlabelled_end ? clips.unlabelled : clips.val).push_back(i);
  }
  return clips;
}

/// What calibration reads of the val clips: each clip's margins and labels,
/// its rollout margins up to the longest horizon tried, and the clips of each
/// category/variant.
struct ValSignals {
  std::vector<ClipSignals> clips;
  std::vector<torch::Tensor> rollout_margins;  ///< per clip, [frames, longest_horizon + 1]
  std::map<std::string, std::vector<std::size_t>> by_category;
};

ValSignals val_signals(WorldModel& model, const TrainingOptions& options, const FrameCache& cache,
                       const std::vector<std::size_t>& val_clips, const ClipResults& val) {
  int longest_horizon = 0;
  for (const RolloutShape& shape : options.rollout_shapes) longest_horizon = std::max(longest_horizon, shape.horizon);
  ValSignals signals;
  for (std::size_t i = 0; i < val_clips.size(); ++i) {
    const CachedClip& clip = cache.clips()[val_clips[i]];
    ClipSignals s;
    s.name = clip.name;
    const torch::Tensor g = clip_margins(model, val.latents[i]);
    s.margin.assign(g.data_ptr<float>(), g.data_ptr<float>() + g.numel());
    signals.rollout_margins.push_back(
        clip_rollout_margins(model, options.architecture, val.latents[i], longest_horizon));
    s.fps = clip.meta.fps;
    s.normal_drive = clip.meta.category == "normal";
    for (const dataset::FrameLabel& label : clip.labels) {
      const std::optional<bool> truth = label.gt_unsafe ? label.gt_unsafe : label.teacher_unsafe;
      s.unsafe.push_back(truth.value_or(false));
      s.known.push_back(truth.has_value());
    }
    for (const dataset::ClipEvent& event : clip.meta.events) {
      s.events.push_back({static_cast<int>(std::lround(event.onset_s * clip.meta.fps)),
                          static_cast<int>(std::lround(event.end_s * clip.meta.fps))});
    }
    signals.clips.push_back(std::move(s));
    signals.by_category[clip.meta.category + "/" + clip.meta.variant].push_back(i);
  }
  return signals;
}

models::ModelMetadata exported_metadata(const TrainingOptions& options, const models::Normalisation& normalisation,
                                        const RolloutShape& rollout, const Calibration& calibration,
                                        const FrameCache& cache) {
  models::ModelMetadata metadata = models::ModelMetadata::with_identity_normalisation(options.architecture);
  metadata.name = options.model_name;
  metadata.normalisation = normalisation;
  metadata.horizon = rollout.horizon;
  metadata.gamma = rollout.gamma;
  metadata.margin = options.classifier.margin;
  metadata.horizontal_fov_deg = rig_of(cache, options.architecture);
  metadata.state_band = calibration.state_band;
  metadata.state_window = calibration.state_window;
  metadata.warning_band = calibration.warning_band;
  metadata.data_hash = cache.data_hash();
  metadata.source_revision = options.source_revision;
  return metadata;
}

/// The calibrated outputs' scores on each category's val clips.
nlohmann::json val_by_category_json(const ValSignals& signals, const Calibration& calibration,
                                    const CalibrationOptions& calibration_options) {
  nlohmann::json per_category = nlohmann::json::object();
  for (const auto& [category, indices] : signals.by_category) {
    std::vector<float> margins, labels;
    std::vector<ClipSignals> subset;
    std::vector<std::vector<bool>> state, warning;
    for (const std::size_t i : indices) {
      const ClipSignals& clip = signals.clips[i];
      margins.insert(margins.end(), clip.margin.begin(), clip.margin.end());
      for (const bool unsafe : clip.unsafe) labels.push_back(unsafe ? -1.0F : 1.0F);
      subset.push_back(clip);
      state.push_back(hysteresis_flags(state_signal(clip.margin, calibration.state_window), calibration.state_band));
      warning.push_back(hysteresis_flags(clip.value, calibration.warning_band));
    }
    per_category[category] = {
        {"margin", scores_json(detection_scores(torch::tensor(margins), torch::tensor(labels)))},
        {"state", outputs_json(score_outputs(subset, state, {}, calibration_options))},
        {"state_or_warning", outputs_json(score_outputs(subset, state, warning, calibration_options))}};
  }
  return per_category;
}

nlohmann::json stage1_json(const TrainingOptions& options, const Stage1Result& stage1) {
  const std::vector<WorldModelLosses>& history = stage1.history;
  const auto mean_of = [&](std::size_t first, std::size_t count, double WorldModelLosses::*field) {
    double sum = 0.0;
    for (std::size_t i = first; i < first + count; ++i) sum += history[i].*field;
    return count > 0 ? sum / static_cast<double>(count) : 0.0;
  };
  const std::size_t window = std::min<std::size_t>(10, history.size());
  const std::size_t last = history.size() - window;
  return {{"steps", options.steps},
          {"steps_this_run", history.size()},
          {"batch", options.batch},
          {"length", options.length},
          {"frames_per_second", stage1.frames_per_second},
          {"seconds", stage1.seconds},
          {"first_loss", mean_of(0, window, &WorldModelLosses::total)},
          {"last_loss", mean_of(last, window, &WorldModelLosses::total)},
          {"last_reconstruction", mean_of(last, window, &WorldModelLosses::reconstruction)},
          {"last_ego", mean_of(last, window, &WorldModelLosses::ego)},
          {"last_kl", mean_of(last, window, &WorldModelLosses::kl)},
          {"last_semantic", mean_of(last, window, &WorldModelLosses::semantic)},
          {"last_overshoot", mean_of(last, window, &WorldModelLosses::overshoot)},
          {"semantic_weight", options.world_model.semantic_weight},
          {"overshoot", options.world_model.overshoot},
          {"overshoot_stride", options.world_model.overshoot_stride},
          {"labels", options.labels.holding == LabelHolding::held ? "held" : "observed"},
          {"labels_min_confidence", options.labels.min_confidence},
          {"view_weights", options.world_model.view_weights},
          {"image_size", options.architecture.image_size}};
}

/// The rollout's classifier at the top level; the state classifier, when
/// there is one, under "state_classifier".
nlohmann::json stage2_json(const ClassifierEpoch& best, const std::optional<ClassifierEpoch>& state_best,
                           float rollout_weight, double seconds, const ClipResults& val) {
  const auto always_safe = [](const torch::Tensor& labels) {
    return detection_scores(torch::ones_like(labels), labels).accuracy;
  };
  const auto epoch_json = [](const ClassifierEpoch& epoch) {
    return nlohmann::json{{"best_epoch", epoch.epoch},
                          {"val_against_teacher", scores_json(epoch.against_teacher)},
                          {"val_against_truth", scores_json(epoch.against_truth)}};
  };
  nlohmann::json json = epoch_json(best);
  json["state_classifier"] = state_best ? epoch_json(*state_best) : nlohmann::json(nullptr);
  json["rollout_weight"] = rollout_weight;
  json["seconds"] = seconds;
  json["val_always_safe_accuracy_against_truth"] = always_safe(val.features.truth);
  json["val_always_safe_accuracy_against_teacher"] = always_safe(val.features.teacher);
  return json;
}

nlohmann::json calibration_json(const RolloutChoice& rollout, const Calibration& calibration,
                                const CalibrationOptions& calibration_options, const OutputShifts& shifts,
                                bool state_classifier, double seconds) {
  return {{"state",
           {{"signal", std::string(state_classifier ? "the state classifier's g_t" : "g_t") + " averaged over " +
                           std::to_string(calibration.state_window) + " ticks"},
            {"window", calibration.state_window},
            {"theta_low", calibration.state_band.theta_low},
            {"theta_high", calibration.state_band.theta_high},
            {"target_false_alarm_rate", calibration_options.state_false_alarm_rate},
            {"target_met", calibration.state_target_met},
            {"scores", outputs_json(calibration.state)}}},
          {"warning",
           {{"signal", "V_t"},
            {"horizon", rollout.shape.horizon},
            {"gamma", rollout.shape.gamma},
            {"rollouts_tried", rollout.tried},
            {"theta_low", calibration.warning_band.theta_low},
            {"theta_high", calibration.warning_band.theta_high},
            {"target_false_alarm_rate", calibration_options.warning_false_alarm_rate},
            {"target_met", calibration.warning_target_met},
            {"scores_with_state", outputs_json(calibration.combined)}}},
          {"false_alarm_standard_errors", calibration_options.false_alarm_standard_errors},
          {"classifier_output_shifted_by", -shifts.warning},
          {"state_classifier_output_shifted_by",
           state_classifier ? nlohmann::json(-shifts.state) : nlohmann::json(nullptr)},
          {"seconds", seconds}};
}

void write_report(const nlohmann::json& report, const std::string& path) {
  std::ofstream file(path);
  file << report.dump(2) << "\n";
  file.close();
  if (!file) throw std::runtime_error(path + ": write failed (disk full?)");
}

}  // namespace

nlohmann::json run_training(const TrainingOptions& options, const TrainingObserver& observer) {
  const auto started = Clock::now();
  if (!fs::path(options.out).parent_path().empty()) fs::create_directories(fs::path(options.out).parent_path());
  at::set_num_threads(options.threads);
  torch::manual_seed(options.seed);
  const models::ModelArchitecture& a = options.architecture;
  if (a.ego_dim != 4 || a.action_dim != 2) {
    throw std::invalid_argument(
        "training reads 4 ego quantities and 2 actions per frame (config/ego.dbc); the "
        "architecture has " +
        std::to_string(a.ego_dim) + " and " + std::to_string(a.action_dim));
  }
  const TrainingClips clips = training_clips(options);
  const FrameCache cache(
      options.dataset, clips.names,
      frame_cache_options(a.views, a.image_size, options.dbc_path, options.threads, observer.on_cache));
  const double cache_seconds = seconds_since(started);
  observer.on_message(std::string(cache.rebuilt() ? "frame cache built: " : "frame cache reused: ") + cache.path() +
                      " (" + std::to_string(cache.frame_count()) + " frames)");
  WorldModel model(a);
  models::Normalisation normalisation;
  Stage1Result stage1;
  if (!options.world_model_file.empty()) {
    normalisation = reuse_world_model(model, options);
    observer.on_message("stage 1 skipped: world model of " + options.world_model_file);
  } else {
    std::vector<std::size_t> world_model_clips = clips.train;
    world_model_clips.insert(world_model_clips.end(), clips.unlabelled.begin(), clips.unlabelled.end());
    normalisation = normalisation_of(cache, world_model_clips);
    stage1 = run_stage1(model, options, cache, clips, normalisation, observer);
  }
  model->eval();

  // Stage 2, on features filtered over whole clips as the daemon computes them.
  const auto stage2_started = Clock::now();
  const ClipResults train =
      filter_clips(model, options, cache, clips.train, normalisation, options.classifier.rollout_steps);
  const ClipResults val = filter_clips(model, options, cache, clips.val, normalisation, {});
  ClassifierOptions classifier_options = options.classifier;
  classifier_options.seed = options.seed;
  const ClassifierEpoch best =
      train_classifier(model->classifier, train.features, val.features, classifier_options, observer.on_epoch);
  std::optional<ClassifierEpoch> state_best;
  if (model->state_classifier) {
    observer.on_message("stage 2: the state classifier, on the posterior features alone");
    state_best = train_classifier(model->state_classifier, train.posterior_features, val.features, classifier_options,
                                  observer.on_epoch);
  }
  const double stage2_seconds = seconds_since(stage2_started);

  // Calibration on the val clips.
  const auto calibration_started = Clock::now();
  ValSignals signals = val_signals(model, options, cache, clips.val, val);
  CalibrationOptions calibration_options = options.calibration;
  calibration_options.margin = options.classifier.margin;
  const RolloutChoice rollout =
      choose_rollout(signals.clips, signals.rollout_margins, options.rollout_shapes, calibration_options);
  Calibration calibration = rollout.calibration;
  const OutputShifts shifts = recentre(model, options.architecture, calibration, signals.clips);
  const double calibration_seconds = seconds_since(calibration_started);

  // Export, and read back through the loader the daemon uses.
  models::save_model(options.out,
                     models::torch_reference::export_weights(
                         model, exported_metadata(options, normalisation, rollout.shape, calibration, cache)));
  (void)models::load_model(options.out);

  const nlohmann::json report = {
      {"model", options.out},
      {"preset", options.preset},
      {"dataset", options.dataset},
      {"data_hash", cache.data_hash()},
      {"source_revision", options.source_revision},
      {"seed", options.seed},
      {"threads", options.threads},
      {"world_model_from",
       options.world_model_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(options.world_model_file)},
      {"clips", {{"train", clips.train.size()}, {"unlabelled", clips.unlabelled.size()}, {"val", clips.val.size()}}},
      {"frame_cache", {{"rebuilt", cache.rebuilt()}, {"frames", cache.frame_count()}, {"seconds", cache_seconds}}},
      {"stage1", stage1_json(options, stage1)},
      {"stage2", stage2_json(best, state_best, options.classifier.rollout_weight, stage2_seconds, val)},
      {"calibration", calibration_json(rollout, calibration, calibration_options, shifts,
                                       static_cast<bool>(model->state_classifier), calibration_seconds)},
      {"val_by_category", val_by_category_json(signals, calibration, calibration_options)},
      {"total_seconds", seconds_since(started)}};
  write_report(report, options.report_path());
  return report;
}

}  // namespace lsre::train
