// Stage 2 (docs/architecture.md section 4): the margin classifier g(f) on the frozen
// world model's features of labelled frames: posterior features, and the
// prior features V_t's rollout reaches k steps ahead against the label at t + k. Signed label y = +1
// safe, -1 unsafe (the teacher's judgement); loss mean ReLU(delta - y g),
// each class weighted by the inverse of its share. Validation accuracy and
// recall of unsafe are computed each epoch, against the teacher and, where
// the clips have it, against the ground truth; the epoch with the best
// accuracy against the teacher is kept (the ground truth is not used to choose).
#pragma once

#include <torch/torch.h>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lsre/models/torch/world_model.hpp"

namespace lsre::train {

struct LabelledFeatures {
  torch::Tensor feature;  ///< [N, deter + stoch]
  torch::Tensor teacher;  ///< [N]: +1 safe, -1 unsafe, 0 unlabelled
  torch::Tensor truth;    ///< [N]: +1 safe, -1 unsafe, 0 unknown
  torch::Tensor weight;   ///< [N] per frame, or undefined: 1 each
};

struct ClassifierOptions {
  int epochs = 40;
  int batch = 256;
  double learning_rate = 1e-3;
  float margin = 1.0F;  ///< delta
  std::uint64_t seed = 1;
  /// Rollout steps k whose prior features also train the classifier (against
  /// the label at t + k); empty: posterior features only (the paper's stage 2).
  std::vector<int> rollout_steps = {5, 10, 20, 30, 40};
  /// What the rollout's features weigh together, the posterior features
  /// weighing 1. Above 1 the classifier learns mostly on the rollout, which is
  /// all it reads when a state classifier judges the frame now (the paper
  /// preset: 10). The loss is not renormalised, so its printed scale grows with it.
  float rollout_weight = 1.0F;
  /// How far each scenario's variants are balanced in the loss: a clip weighs
  /// (its category's clips / (variants x its variant's clips))^balance; 0: every clip alike.
  double variant_balance = 0.0;
};

struct DetectionScores {
  double accuracy = 0.0;
  double recall = 0.0;  ///< of unsafe frames
  long frames = 0;
};

/// A clip's category and variant, as meta.json names them.
struct ClipGroup {
  std::string category, variant;
};

/// Each clip's weight in stage 2's loss: (its category's clips / (the
/// category's variants x its variant's clips))^balance; 0 gives 1 each.
std::vector<float> variant_balanced_weights(const std::vector<ClipGroup>& clips, double balance);

/// Accuracy and recall of sign(g) < 0 against `labels` (+1 / -1; 0 skipped).
DetectionScores detection_scores(const torch::Tensor& margin, const torch::Tensor& labels);

struct ClassifierEpoch {
  int epoch = 0;
  double loss = 0.0;  ///< training hinge loss
  DetectionScores against_teacher, against_truth;
};

/// Trains `classifier` (a world model's classifier or state classifier; the
/// world model is not touched) and leaves it at the best epoch.
ClassifierEpoch train_classifier(models::torch_reference::Classifier& classifier, const LabelledFeatures& train,
                                 const LabelledFeatures& validation, const ClassifierOptions& options,
                                 const std::function<void(const ClassifierEpoch&)>& on_epoch);

}  // namespace lsre::train
