// The training-only heads (see training_heads.hpp).
#include "lsre/models/torch/training_heads.hpp"

#include <stdexcept>

namespace lsre::models::torch_reference {

ViewDecoderImpl::ViewDecoderImpl(const ModelArchitecture& a, int output_side)
    : views_(a.view_count()), output_side_(output_side) {
  if (output_side < 8 || output_side > a.image_size || a.image_size % output_side != 0) {
    throw std::invalid_argument("decoder side must divide the image size and be at least 8, got " +
                                std::to_string(output_side));
  }
  hidden_ = register_module("hidden", torch::nn::Linear(a.feature_size(), kHidden));
  out_ = register_module("out", torch::nn::Linear(kHidden, views_ * 3 * output_side * output_side));
}

torch::Tensor ViewDecoderImpl::forward(const torch::Tensor& feature) {
  return out_->forward(torch::elu(hidden_->forward(feature)))
      .reshape({feature.size(0), views_, 3, output_side_, output_side_});
}

EgoHeadImpl::EgoHeadImpl(const ModelArchitecture& a) {
  hidden_ = register_module("hidden", torch::nn::Linear(a.feature_size(), a.hidden));
  out_ = register_module("out", torch::nn::Linear(a.hidden, a.ego_dim));
}

torch::Tensor EgoHeadImpl::forward(const torch::Tensor& feature) {
  return out_->forward(torch::elu(hidden_->forward(feature)));
}

SemanticHeadImpl::SemanticHeadImpl(const ModelArchitecture& a) {
  hidden_ = register_module("hidden", torch::nn::Linear(a.feature_size(), a.hidden));
  out_ = register_module("out", torch::nn::Linear(a.hidden, 1));
}

torch::Tensor SemanticHeadImpl::forward(const torch::Tensor& feature) {
  return out_->forward(torch::elu(hidden_->forward(feature))).squeeze(-1);
}

}  // namespace lsre::models::torch_reference
