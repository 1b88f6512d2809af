// Stage 2 (see classifier_stage.hpp).
#include "lsre/train/classifier_stage.hpp"

#include <cmath>
#include <map>
#include <stdexcept>

#include "lsre/train/training_diverged.hpp"

namespace lsre::train {

std::vector<float> variant_balanced_weights(const std::vector<ClipGroup>& clips, double balance) {
  std::map<std::string, std::map<std::string, int>> variants;  // category -> variant -> clips
  for (const ClipGroup& clip : clips) ++variants[clip.category][clip.variant];
  std::vector<float> weights;
  weights.reserve(clips.size());
  for (const ClipGroup& clip : clips) {
    const std::map<std::string, int>& of_category = variants[clip.category];
    int in_category = 0;
    for (const auto& [variant, count] : of_category) in_category += count;
    const double share = static_cast<double>(in_category) /
                         (static_cast<double>(of_category.size()) * of_category.at(clip.variant));
    weights.push_back(static_cast<float>(std::pow(share, balance)));
  }
  return weights;
}

DetectionScores detection_scores(const torch::Tensor& margin, const torch::Tensor& labels) {
  const torch::Tensor known = labels != 0;
  const torch::Tensor flagged = margin < 0;
  const torch::Tensor unsafe = labels < 0;
  DetectionScores scores;
  scores.frames = known.sum().item<long>();
  if (scores.frames == 0) return scores;
  scores.accuracy = ((flagged == unsafe) & known).sum().item<double>() / static_cast<double>(scores.frames);
  const long unsafe_count = unsafe.sum().item<long>();
  scores.recall = unsafe_count == 0 ? 0.0 : (flagged & unsafe).sum().item<double>() / static_cast<double>(unsafe_count);
  return scores;
}

ClassifierEpoch train_classifier(models::torch_reference::Classifier& classifier, const LabelledFeatures& train,
                                 const LabelledFeatures& validation, const ClassifierOptions& options,
                                 const std::function<void(const ClassifierEpoch&)>& on_epoch) {
  const torch::Tensor labelled = (train.teacher != 0).nonzero().squeeze(1);
  if (labelled.numel() == 0)
    throw std::runtime_error("stage 2: no training frame has a teacher label (run lsre label)");
  const torch::Tensor feature = train.feature.index_select(0, labelled).detach();
  const torch::Tensor label = train.teacher.index_select(0, labelled);
  const double unsafe_count = (label < 0).sum().item<double>();
  const double count = static_cast<double>(label.numel());
  if (unsafe_count == 0 || unsafe_count == count) {
    throw std::runtime_error("stage 2: the training labels hold one class only; the classifier needs both");
  }
  // Each class weighs as much as the other in the loss, with the frames' own weights.
  const torch::Tensor sample_weight =
      train.weight.defined() ? train.weight.index_select(0, labelled) : torch::ones_like(label);
  const double unsafe_weight = (sample_weight * (label < 0)).sum().item<double>();
  const double total_weight = sample_weight.sum().item<double>();
  const torch::Tensor weight =
      sample_weight * torch::where(label < 0, torch::full_like(label, total_weight / (2.0 * unsafe_weight)),
                                   torch::full_like(label, total_weight / (2.0 * (total_weight - unsafe_weight))));
  if ((validation.teacher != 0).sum().item<long>() == 0) {
    throw std::runtime_error("stage 2: no val frame has a teacher label (run lsre label on the val clips)");
  }
  torch::optim::Adam optimizer(classifier->parameters(), torch::optim::AdamOptions(options.learning_rate));
  torch::manual_seed(options.seed);
  ClassifierEpoch best;
  best.against_teacher.accuracy = -1.0;
  std::vector<torch::Tensor> best_state;
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    const torch::Tensor order = torch::randperm(label.numel(), torch::kLong);
    double loss_sum = 0.0;
    long batches = 0;
    for (std::int64_t first = 0; first < label.numel(); first += options.batch) {
      const torch::Tensor index = order.slice(0, first, std::min<std::int64_t>(first + options.batch, label.numel()));
      const torch::Tensor g = classifier->forward(feature.index_select(0, index));
      const torch::Tensor hinge =
          (torch::relu(options.margin - label.index_select(0, index) * g) * weight.index_select(0, index)).mean();
      optimizer.zero_grad();
      hinge.backward();
      optimizer.step();
      loss_sum += hinge.item<double>();
      ++batches;
    }
    ClassifierEpoch result;
    result.epoch = epoch;
    result.loss = loss_sum / static_cast<double>(batches);
    if (!std::isfinite(result.loss)) {
      throw TrainingDiverged("stage 2 epoch " + std::to_string(epoch) + ": the hinge loss is not finite");
    }
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor g = classifier->forward(validation.feature);
      result.against_teacher = detection_scores(g, validation.teacher);
      result.against_truth = detection_scores(g, validation.truth);
    }
    on_epoch(result);
    if (result.against_teacher.accuracy > best.against_teacher.accuracy) {
      best = result;
      best_state.clear();
      for (const torch::Tensor& parameter : classifier->parameters()) best_state.push_back(parameter.detach().clone());
    }
  }
  torch::NoGradGuard no_grad;
  auto parameters = classifier->parameters();
  for (std::size_t i = 0; i < parameters.size(); ++i) parameters[i].copy_(best_state[i]);
  return best;
}

}  // namespace lsre::train
