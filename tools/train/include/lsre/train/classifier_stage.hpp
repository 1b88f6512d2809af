// Stage 2 (DESIGN.md section 4): the margin classifier g(f) on the frozen
// world model's posterior features of labelled frames. Signed label y = +1
// safe, -1 unsafe (the teacher's judgement); loss mean ReLU(delta - y g),
// each class weighted by the inverse of its share. Validation accuracy and
// recall of unsafe are computed each epoch, against the teacher and, where
// the clips have it, against the ground truth; the epoch with the best
// accuracy against the teacher is kept (the ground truth is not used to choose).
#pragma once

#include <torch/torch.h>
#include <cstdint>
#include <functional>

#include "lsre/models/torch/world_model.hpp"

namespace lsre::train {

struct LabelledFeatures {
  torch::Tensor feature;  ///< [N, deter + stoch]
  torch::Tensor teacher;  ///< [N]: +1 safe, -1 unsafe, 0 unlabelled
  torch::Tensor truth;    ///< [N]: +1 safe, -1 unsafe, 0 unknown
};

struct ClassifierOptions {
  int epochs = 40;
  int batch = 256;
  double learning_rate = 1e-3;
  float margin = 1.0F;  ///< delta
  std::uint64_t seed = 1;
};

struct DetectionScores {
  double accuracy = 0.0;
  double recall = 0.0;  ///< of unsafe frames
  long frames = 0;
};

/// Accuracy and recall of sign(g) < 0 against `labels` (+1 / -1; 0 skipped).
DetectionScores detection_scores(const torch::Tensor& margin, const torch::Tensor& labels);

struct ClassifierEpoch {
  int epoch = 0;
  double loss = 0.0;  ///< training hinge loss
  DetectionScores against_teacher, against_truth;
};

/// Trains `world_model->classifier` (the rest is not touched) and leaves it at the best epoch.
ClassifierEpoch train_classifier(models::torch_reference::WorldModel& world_model, const LabelledFeatures& train,
                                 const LabelledFeatures& validation, const ClassifierOptions& options,
                                 const std::function<void(const ClassifierEpoch&)>& on_epoch);

}  // namespace lsre::train
