// One clip through the model, its ablations and the baselines (see clip_evaluation.hpp).
#include "lsre/eval/clip_evaluation.hpp"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "lsre/dataset/labels_csv.hpp"
#include "lsre/hal/rgb_image.hpp"
#include "lsre/label/emulated_teacher.hpp"
#include "lsre/sim/clip_writer.hpp"
#include "lsre/sim/plan_branch.hpp"
#include "lsre/sim/rules.hpp"

namespace lsre::eval {
namespace {

namespace fs = std::filesystem;

models::MonitorConfig with_plans(const std::vector<models::ActionPlan>& plans) {
  models::MonitorConfig config;
  config.counterfactual_plans = plans;
  return config;
}

models::MonitorConfig without_plans() {
  models::MonitorConfig config;
  config.counterfactual_plans.clear();
  return config;
}

std::unique_ptr<models::Monitor> variant_monitor(const models::Model& model, const RolloutVariant& variant) {
  models::Model changed = model;  // the Monitor copies the weights; the copy goes away
  changed.metadata.horizon = variant.horizon;
  changed.metadata.gamma = variant.gamma;
  return std::make_unique<models::Monitor>(changed, without_plans());
}

std::string labels_path(const dataset::ClipMeta& meta) { return (fs::path(meta.folder) / "labels.csv").string(); }

std::vector<dataset::FrameLabel> read_clip_labels(const dataset::ClipMeta& meta) {
  const std::string path = labels_path(meta);
  std::vector<dataset::FrameLabel> labels = dataset::read_labels_csv(path);
  if (static_cast<int>(labels.size()) != meta.frames) {
    throw std::runtime_error(path + ": " + std::to_string(labels.size()) + " frames, meta.json says " +
                             std::to_string(meta.frames));
  }
  return labels;
}

std::vector<bool> ground_truth(const dataset::ClipMeta& meta, const std::vector<dataset::FrameLabel>& labels) {
  std::vector<bool> truth;
  for (const dataset::FrameLabel& label : labels) {
    if (!label.gt_unsafe) {
      throw std::runtime_error(labels_path(meta) + ": frame " + std::to_string(label.frame) +
                               " has no gt_unsafe; the evaluation needs labelled clips");
    }
    truth.push_back(*label.gt_unsafe);
  }
  return truth;
}

/// The teacher's answer on each key frame must be the label it wrote there.
void check_key_frames(const dataset::ClipMeta& meta, const std::vector<dataset::FrameLabel>& labels,
                      const std::vector<bool>& teacher) {
  for (const dataset::FrameLabel& label : labels) {
    if (!label.key_frame || !label.teacher_unsafe) continue;
    const bool answer = teacher.at(static_cast<std::size_t>(label.frame));
    if (*label.teacher_unsafe == answer) continue;
    throw std::runtime_error(labels_path(meta) + ": key frame " + std::to_string(label.frame) + " has teacher_unsafe " +
                             (*label.teacher_unsafe ? "1" : "0") + ", but the emulated teacher of the dataset's " +
                             "teacher.json answers " + (answer ? "1" : "0") +
                             ": these labels are not that teacher's (edited, or labelled with other errors); "
                             "label the dataset again with lsre label");
  }
}

void check_views(const dataset::ClipMeta& meta, const models::ModelArchitecture& architecture) {
  if (meta.views == architecture.views) return;
  const auto joined = [](const std::vector<std::string>& views) {
    std::string text;
    for (const std::string& view : views) text += (text.empty() ? "" : ",") + view;
    return text;
  };
  throw std::runtime_error(meta.folder + "/meta.json: views " + joined(meta.views) + ", the model takes " +
                           joined(architecture.views));
}

void check_rig(const dataset::ClipMeta& meta, const models::ModelMetadata& model) {
  for (std::size_t view = 0; view < meta.views.size(); ++view) {
    const double clip_fov = meta.horizontal_fov_deg[view];
    const double model_fov = model.horizontal_fov_deg[view];
    if (clip_fov > 0.0 && std::abs(clip_fov - model_fov) > 0.01) {  // 0: meta.json does not say
      throw std::runtime_error(meta.folder + "/meta.json: the " + meta.views[view] + " camera's field of view is " +
                               std::to_string(clip_fov) + " degrees, the model was trained for " +
                               std::to_string(model_fov) + " (make the dataset with lsre sim --fov)");
    }
  }
}

/// The frame's views as RGB images of the model's size, in `images`, decoded
/// as lsred's replay camera decodes them.
void load_views(const dataset::ClipMeta& meta, int frame, int image_size, std::vector<hal::RgbImage>& images) {
  for (std::size_t view = 0; view < meta.views.size(); ++view) {
    const std::string path = dataset::view_image_path(meta.folder, meta.views[view], frame);
    images[view] = hal::read_rgb_image(path);
    if (images[view].width != image_size || images[view].height != image_size) {
      throw std::runtime_error(path + ": " + std::to_string(images[view].width) + "x" +
                               std::to_string(images[view].height) + ", the model takes " + std::to_string(image_size) +
                               "x" + std::to_string(image_size));
    }
  }
}

std::vector<bool> heuristic_flags(const dataset::ClipMeta& meta, const std::vector<dataset::EgoSample>& ego) {
  const sim::ClipLabels labels = sim::simulate_labels(label::simulated_clip_spec(meta), meta.fps);
  const double range = heuristic_range_m(meta.category);
  std::vector<bool> flags;
  for (std::size_t t = 0; t < labels.cues.size(); ++t) {
    flags.push_back(ego.at(t).ego[0] > kHeuristicMovingSpeed && labels.cues[t].hazard_distance <= range);
  }
  return flags;
}

std::vector<bool> teacher_flags(const dataset::ClipMeta& meta, const std::vector<bool>& truth,
                                const label::EmulatedTeacherErrors& errors) {
  std::vector<int> every_frame(truth.size());
  for (std::size_t i = 0; i < every_frame.size(); ++i) every_frame[i] = static_cast<int>(i);
  std::vector<bool> flags;
  for (const label::TeacherJudgement& judgement : label::EmulatedTeacher(errors).judge_clip(meta, truth, every_frame)) {
    flags.push_back(judgement.unsafe);
  }
  return flags;
}

/// The plans as the simulator's ego follows them: the held action (NaN holds
/// both commands), then each counterfactual plan's acceleration and steering.
std::vector<sim::EgoPlan> simulator_plans(const std::vector<models::ActionPlan>& plans) {
  std::vector<sim::EgoPlan> simulated = {sim::EgoPlan{}};
  for (const models::ActionPlan& plan : plans) {
    if (plan.action.size() != 2) {
      throw std::invalid_argument("counterfactual plan '" + plan.name + "' has " + std::to_string(plan.action.size()) +
                                  " action values; the simulator's ego takes 2 (acceleration, steering command)");
    }
    simulated.push_back({plan.action[0], plan.action[1]});
  }
  return simulated;
}

PlanBranches plan_branches(const dataset::ClipMeta& meta, const std::vector<sim::EgoPlan>& plans, int horizon) {
  PlanBranches branches;
  for (int frame = 0; frame < meta.frames; frame += kBranchEvery) branches.frames.push_back(frame);
  branches.broken = sim::branch_outcomes(label::simulated_clip_spec(meta), meta.fps, branches.frames, plans, horizon);
  return branches;
}

}  // namespace

std::vector<bool> state_or_warning(const MonitorTrace& trace) {
  std::vector<bool> flags(trace.flagged.size());
  for (std::size_t t = 0; t < flags.size(); ++t) flags[t] = trace.flagged[t] || trace.warning[t];
  return flags;
}

double heuristic_range_m(const std::string& category) {
  const sim::RuleLimits limits;
  if (category == "emergency_vehicle") return limits.emergency_behind;
  if (category == "construction_zone") return limits.closure_ahead;
  if (category == "school_bus") return limits.school_bus_range;
  return limits.school_bus_range;  // normal driving has no active hazard; any range gives no flag
}

ClipEvaluator::ClipEvaluator(const models::Model& model, const std::vector<models::ActionPlan>& plans,
                             const std::vector<RolloutVariant>& variants, std::string dbc_path, TeacherBaseline teacher)
    : model_(model),
      dbc_path_(std::move(dbc_path)),
      teacher_(teacher),
      shipped_(model, with_plans(plans)),
      plans_(plans) {
  (void)simulator_plans(plans_);  // refuses a plan the simulator cannot drive now, not at the first clip
  for (const RolloutVariant& variant : variants) variant_monitors_.push_back(variant_monitor(model, variant));
}

ClipResult ClipEvaluator::evaluate(const std::string& clip_folder) {
  ClipResult result;
  result.meta = dataset::load_clip_meta(clip_folder);
  const dataset::ClipMeta& meta = result.meta;
  const models::ModelArchitecture& architecture = model_.metadata.architecture;
  check_views(meta, architecture);
  check_rig(meta, model_.metadata);
  const std::vector<dataset::FrameLabel> labels = read_clip_labels(meta);
  result.truth = ground_truth(meta, labels);
  result.teacher_every_frame = teacher_flags(meta, result.truth, teacher_.errors);
  if (teacher_.labelled_the_clips) check_key_frames(meta, labels, result.teacher_every_frame);
  const std::vector<dataset::EgoSample> ego = dataset::read_clip_ego(meta, dbc_path_);
  result.heuristic = heuristic_flags(meta, ego);
  result.branches = plan_branches(meta, simulator_plans(plans_), model_.metadata.horizon);

  shipped_.reset();
  for (auto& monitor : variant_monitors_) monitor->reset();
  result.variant_values.assign(variant_monitors_.size(), {});
  std::vector<hal::RgbImage> images(meta.views.size());
  std::vector<const std::uint8_t*> views(meta.views.size());
  MonitorTrace& trace = result.shipped;
  for (int frame = 0; frame < meta.frames; ++frame) {
    load_views(meta, frame, architecture.image_size, images);
    for (std::size_t view = 0; view < images.size(); ++view) views[view] = images[view].pixels.data();
    const dataset::EgoSample& sample = ego[static_cast<std::size_t>(frame)];
    models::Observation observation;
    observation.views = views;
    observation.ego = sample.ego;
    observation.action = sample.action;
    const models::RiskReport report = shipped_.step(observation);
    trace.margin.push_back(report.margin);
    trace.value.push_back(report.value);
    trace.state_signal.push_back(report.state_signal);
    trace.flagged.push_back(report.unsafe);
    trace.warning.push_back(report.warning);
    trace.faults.push_back(report.faults);
    trace.counterfactual_values.push_back(report.counterfactual_values);
    trace.step_ns.push_back(report.timings.total_ns);
    for (std::size_t v = 0; v < variant_monitors_.size(); ++v) {
      result.variant_values[v].push_back(variant_monitors_[v]->step(observation).value);
    }
  }
  return result;
}

}  // namespace lsre::eval
