// The LSRE model as libtorch modules: the encoder, the Dreamer-style RSSM
// (GRU with LayerNorm, prior and posterior heads) and the margin classifier
// (docs/architecture.md section 4). Parameter names are the model file's tensor names.
// Training builds on these; the CPU and CUDA engines are tested against them.
#pragma once

#include <torch/torch.h>

#include "lsre/models/model_file.hpp"

namespace lsre::models::torch_reference {

/// Mean and standard deviation of a Gaussian head.
struct Gaussian {
  torch::Tensor mean;
  torch::Tensor std;
};

class EncoderImpl : public torch::nn::Module {
 public:
  explicit EncoderImpl(const ModelArchitecture& architecture);
  /// views: [B, V, 3, H, W] already normalised; ego: [B, ego_dim] normalised. Returns [B, embed].
  torch::Tensor forward(const torch::Tensor& views, const torch::Tensor& ego);

 private:
  std::vector<torch::nn::Conv2d> convs_;
  torch::nn::Linear embed_{nullptr};
};
TORCH_MODULE(Encoder);

class RssmImpl : public torch::nn::Module {
 public:
  explicit RssmImpl(const ModelArchitecture& architecture);
  /// h' = GRU(ELU(input([z, a])), h): the deterministic transition.
  torch::Tensor transition(const torch::Tensor& h, const torch::Tensor& z, const torch::Tensor& action);
  Gaussian prior(const torch::Tensor& h);
  Gaussian posterior(const torch::Tensor& h, const torch::Tensor& embed);

 private:
  Gaussian head(torch::nn::Linear& hidden, torch::nn::Linear& out, const torch::Tensor& input);

  int deter_;
  torch::nn::Linear input_{nullptr}, gru_{nullptr};
  torch::nn::LayerNorm gru_norm_{nullptr};
  torch::nn::Linear prior_hidden_{nullptr}, prior_out_{nullptr};
  torch::nn::Linear posterior_hidden_{nullptr}, posterior_out_{nullptr};
};
TORCH_MODULE(Rssm);

class ClassifierImpl : public torch::nn::Module {
 public:
  explicit ClassifierImpl(const ModelArchitecture& architecture);
  /// feature [B, deter + stoch] -> margin g [B]
  torch::Tensor forward(const torch::Tensor& feature);

 private:
  std::vector<torch::nn::Linear> layers_;
};
TORCH_MODULE(Classifier);

class WorldModelImpl : public torch::nn::Module {
 public:
  explicit WorldModelImpl(const ModelArchitecture& architecture);
  Encoder encoder{nullptr};
  Rssm rssm{nullptr};
  Classifier classifier{nullptr};        ///< g of V_t's rollout (and of the state without a state classifier)
  Classifier state_classifier{nullptr};  ///< the risk state's g; null unless the architecture has one

  /// The classifier whose g_t is the risk state's.
  Classifier& risk_state_classifier() { return state_classifier ? state_classifier : classifier; }
};
TORCH_MODULE(WorldModel);

/// uint8 views [B, V, H, W, 3] (as cameras give them) -> float [B, V, 3, H, W] in [-0.5, 0.5].
torch::Tensor normalise_views(const torch::Tensor& views_uint8);

/// Copies a model's tensors into the module's parameters (names must match).
void load_weights(WorldModel& module, const Model& model);

/// The module's parameters as a model with `metadata`.
Model export_weights(WorldModel& module, const ModelMetadata& metadata);

}  // namespace lsre::models::torch_reference
