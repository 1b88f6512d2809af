// Stage 1 (docs/architecture.md section 4, paper section IV.C): the world model learns
// the scenes' dynamics from sequences of all training clips, labelled or not.
// Loss = reconstruction of the four views (each view weighted) + prediction
// of the next ego state + KL between posterior and prior with balancing
// (dynamics 0.5, representation 0.1) and free nats + the semantic head's
// class-balanced cross-entropy against the observed labels, on posterior
// features and on open-loop prior features k = 1..overshoot steps ahead
// against the label at t + k (latent overshooting: the rollout's features
// are then ones the labels have shaped); Adam with gradient clipping. With a
// semantic weight of 0 it is the paper's stage 1. A loss that turns NaN or
// infinite stops training with the step and the loss named.
#pragma once

#include <torch/torch.h>
#include <string>
#include <utility>
#include <vector>

#include "lsre/models/torch/training_heads.hpp"
#include "lsre/models/torch/world_model.hpp"
#include "lsre/train/sequence_loader.hpp"
#include "lsre/train/training_diverged.hpp"

namespace lsre::train {

struct WorldModelOptions {
  int decoder_side = 32;  ///< views are reconstructed at this size (area-downscaled targets)
  /// Weight of each view's reconstruction, in the model's view order; empty: 1 each.
  std::vector<double> view_weights;
  double semantic_weight = 0.0;  ///< of the semantic head's loss; 0: no semantic head (the paper's stage 1)
  int overshoot = 0;             ///< open-loop prior steps the semantic head also learns on
  /// Overshooting starts from one frame in this many, a different one each step: its cost falls as
  /// much, and over the steps every frame is a start.
  int overshoot_stride = 1;
  double learning_rate = 3e-4;
  double gradient_clip = 100.0;  ///< on the global norm
  double kl_dynamics = 0.5;
  double kl_representation = 0.1;
  double free_nats = 1.0;
  double ego_weight = 1.0;
};

struct WorldModelLosses {
  double total = 0.0;
  double reconstruction = 0.0;  ///< summed squared error per frame, over the pixels of every view
  double ego = 0.0;             ///< summed squared error of the predicted next ego state (normalised)
  double kl = 0.0;              ///< KL(posterior || prior) in nats, before free nats
  double semantic = 0.0;        ///< the semantic head's cross-entropy on posterior features
  double overshoot = 0.0;       ///< the same on open-loop prior features, over k = 1..overshoot
};

class WorldModelStage {
 public:
  /// `unsafe_share`: of the training labels, to balance the semantic loss's classes.
  WorldModelStage(models::torch_reference::WorldModel& model, const models::ModelArchitecture& architecture,
                  const WorldModelOptions& options, double unsafe_share);

  /// One gradient step on `batch`; throws TrainingDiverged.
  WorldModelLosses train_step(const SequenceBatch& batch, std::int64_t step);

  /// Modules (world model and training heads) and the optimiser's state.
  void save(torch::serialize::OutputArchive& archive);
  void load(torch::serialize::InputArchive& archive);

 private:
  /// `phase`: which frames the overshooting starts from (see overshoot_stride).
  WorldModelLosses forward(const SequenceBatch& batch, std::int64_t phase, torch::Tensor& total);
  /// Class-balanced cross-entropy of the semantic head on `feature` [N, F] against labels [N]; summed, with the count.
  std::pair<torch::Tensor, torch::Tensor> semantic_loss(const torch::Tensor& feature, const torch::Tensor& unsafe,
                                                        const torch::Tensor& known);
  /// Reconstruction error per frame, each view weighted.
  torch::Tensor reconstruction_loss(const torch::Tensor& feature, const torch::Tensor& pixels);

  models::torch_reference::WorldModel& model_;
  models::ModelArchitecture architecture_;
  WorldModelOptions options_;
  models::torch_reference::ViewDecoder decoder_;
  models::torch_reference::EgoHead ego_head_;
  models::torch_reference::SemanticHead semantic_head_;
  torch::Tensor view_weights_;  // [V]
  double unsafe_weight_ = 1.0, safe_weight_ = 1.0;
  std::vector<torch::Tensor> parameters_;
  torch::optim::Adam optimizer_;
};

/// Convolution weights channel-last, like the views: oneDNN then runs the
/// encoder's forward and backward about 2x faster. Stage 1 and every later
/// use of a world model (whole-clip features, --world-model) share it, so
/// they compute in the same order and give the same numbers.
void use_channels_last(torch::nn::Module& module);

/// KL(q || p) of diagonal Gaussians, summed over the last dimension.
torch::Tensor gaussian_kl(const models::torch_reference::Gaussian& q, const models::torch_reference::Gaussian& p);

}  // namespace lsre::train
