// Stage 1 (DESIGN.md section 4, paper section IV.C): the world model learns
// the scenes' dynamics from sequences of all training clips, labelled or not.
// Loss = reconstruction of the four views + prediction of the next ego state
// + KL between posterior and prior with balancing (dynamics 0.5,
// representation 0.1) and free nats; Adam with gradient clipping. A loss that
// turns NaN or infinite stops training with the step and the loss named.
#pragma once

#include <torch/torch.h>
#include <string>

#include "lsre/models/torch/training_heads.hpp"
#include "lsre/models/torch/world_model.hpp"
#include "lsre/train/sequence_loader.hpp"
#include "lsre/train/training_diverged.hpp"

namespace lsre::train {

struct WorldModelOptions {
  int decoder_side = 32;  ///< views are reconstructed at this size (area-downscaled targets)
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
};

class WorldModelStage {
 public:
  WorldModelStage(models::torch_reference::WorldModel& model, const models::ModelArchitecture& architecture,
                  const WorldModelOptions& options);

  /// One gradient step on `batch`; throws TrainingDiverged.
  WorldModelLosses train_step(const SequenceBatch& batch, std::int64_t step);

  /// Modules (world model and training heads) and the optimiser's state.
  void save(torch::serialize::OutputArchive& archive);
  void load(torch::serialize::InputArchive& archive);

 private:
  WorldModelLosses forward(const SequenceBatch& batch, torch::Tensor& total);

  models::torch_reference::WorldModel& model_;
  models::ModelArchitecture architecture_;
  WorldModelOptions options_;
  models::torch_reference::ViewDecoder decoder_;
  models::torch_reference::EgoHead ego_head_;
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
