// The heads that only training needs (docs/architecture.md section 4): a decoder
// that reconstructs the four views from the feature f = [h, z], a head
// that predicts the ego state, and the semantic head. They live outside WorldModel so that the
// exported model file holds the inference tensors only.
#pragma once

#include <torch/torch.h>

#include "lsre/models/architecture.hpp"

namespace lsre::models::torch_reference {

class ViewDecoderImpl : public torch::nn::Module {
 public:
  /// Reconstructs each view at `output_side` pixels (dividing the image size;
  /// the targets are area-downscaled to it) through one hidden layer. An MLP,
  /// not transposed convolutions: libtorch 1.13 runs ConvTranspose2d's
  /// backward on its slow CPU path, which took 80 % of a stage-1 step.
  ViewDecoderImpl(const ModelArchitecture& architecture, int output_side);
  /// feature [N, deter + stoch] -> [N, V, 3, side, side], in the normalised range of the inputs.
  torch::Tensor forward(const torch::Tensor& feature);
  [[nodiscard]] int output_side() const noexcept { return output_side_; }

 private:
  static constexpr int kHidden = 512;
  int views_, output_side_;
  torch::nn::Linear hidden_{nullptr}, out_{nullptr};
};
TORCH_MODULE(ViewDecoder);

class EgoHeadImpl : public torch::nn::Module {
 public:
  explicit EgoHeadImpl(const ModelArchitecture& architecture);
  /// feature [N, deter + stoch] -> normalised ego state [N, ego_dim]
  torch::Tensor forward(const torch::Tensor& feature);

 private:
  torch::nn::Linear hidden_{nullptr}, out_{nullptr};
};
TORCH_MODULE(EgoHead);

/// The semantic head (docs/architecture.md section 4, the analogue of Dreamer's reward
/// head): a logit of "unsafe" from the feature, trained with the world model
/// so that its gradient shapes the latent. Training only: the shipped
/// classifier is stage 2's margin classifier on the frozen features.
class SemanticHeadImpl : public torch::nn::Module {
 public:
  explicit SemanticHeadImpl(const ModelArchitecture& architecture);
  /// feature [N, deter + stoch] -> logit [N], positive for unsafe
  torch::Tensor forward(const torch::Tensor& feature);

 private:
  torch::nn::Linear hidden_{nullptr}, out_{nullptr};
};
TORCH_MODULE(SemanticHead);

}  // namespace lsre::models::torch_reference
