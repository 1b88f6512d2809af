// The libtorch modules (see world_model.hpp).
#include "lsre/models/torch/world_model.hpp"

namespace lsre::models::torch_reference {
namespace {

torch::nn::Linear make_linear(int inputs, int outputs, bool bias = true) {
  return torch::nn::Linear(torch::nn::LinearOptions(inputs, outputs).bias(bias));
}

}  // namespace

EncoderImpl::EncoderImpl(const ModelArchitecture& a) {
  int in_channels = 3;
  for (std::size_t i = 0; i < a.channels.size(); ++i) {
    convs_.push_back(register_module(
        "conv" + std::to_string(i + 1),
        torch::nn::Conv2d(torch::nn::Conv2dOptions(in_channels, a.channels[i], a.kernel).stride(a.stride))));
    in_channels = a.channels[i];
  }
  embed_ = register_module("embed", make_linear(a.encoder_features(), a.embed));
}

torch::Tensor EncoderImpl::forward(const torch::Tensor& views, const torch::Tensor& ego) {
  const auto batch = views.size(0);
  torch::Tensor x = views.flatten(0, 1);  // [B*V, 3, H, W]
  for (auto& conv : convs_) x = torch::elu(conv->forward(x));
  x = x.reshape({batch, -1});  // per batch: view, then channel, then row, then column
  return torch::elu(embed_->forward(torch::cat({x, ego}, 1)));
}

RssmImpl::RssmImpl(const ModelArchitecture& a) : deter_(a.deter) {
  input_ = register_module("input", make_linear(a.stoch + a.action_dim, a.hidden));
  gru_ = register_module("gru", make_linear(a.hidden + a.deter, 3 * a.deter, /*bias=*/false));
  gru_norm_ = register_module("gru_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({3 * a.deter})));
  prior_hidden_ = register_module("prior_hidden", make_linear(a.deter, a.hidden));
  prior_out_ = register_module("prior_out", make_linear(a.hidden, 2 * a.stoch));
  posterior_hidden_ = register_module("posterior_hidden", make_linear(a.deter + a.embed, a.hidden));
  posterior_out_ = register_module("posterior_out", make_linear(a.hidden, 2 * a.stoch));
}

torch::Tensor RssmImpl::transition(const torch::Tensor& h, const torch::Tensor& z, const torch::Tensor& action) {
  const torch::Tensor x = torch::elu(input_->forward(torch::cat({z, action}, 1)));
  const torch::Tensor parts = gru_norm_->forward(gru_->forward(torch::cat({x, h}, 1)));
  const auto chunks = parts.split(deter_, 1);
  const torch::Tensor reset = torch::sigmoid(chunks[0]);
  const torch::Tensor candidate = torch::tanh(reset * chunks[1]);
  const torch::Tensor update = torch::sigmoid(chunks[2] - 1.0);
  return update * candidate + (1.0 - update) * h;
}

Gaussian RssmImpl::head(torch::nn::Linear& hidden, torch::nn::Linear& out, const torch::Tensor& input) {
  const auto chunks = out->forward(torch::elu(hidden->forward(input))).chunk(2, 1);
  return {chunks[0], 2.0 * torch::sigmoid(chunks[1] / 2.0) + 0.1};
}

Gaussian RssmImpl::prior(const torch::Tensor& h) { return head(prior_hidden_, prior_out_, h); }

Gaussian RssmImpl::posterior(const torch::Tensor& h, const torch::Tensor& embed) {
  return head(posterior_hidden_, posterior_out_, torch::cat({h, embed}, 1));
}

ClassifierImpl::ClassifierImpl(const ModelArchitecture& a) {
  int inputs = a.feature_size();
  for (std::size_t i = 0; i <= a.classifier_hidden.size(); ++i) {
    const int outputs = i < a.classifier_hidden.size() ? a.classifier_hidden[i] : 1;
    layers_.push_back(register_module("layer" + std::to_string(i + 1), make_linear(inputs, outputs)));
    inputs = outputs;
  }
}

torch::Tensor ClassifierImpl::forward(const torch::Tensor& feature) {
  torch::Tensor x = feature;
  for (std::size_t i = 0; i + 1 < layers_.size(); ++i) x = torch::elu(layers_[i]->forward(x));
  return layers_.back()->forward(x).squeeze(1);
}

WorldModelImpl::WorldModelImpl(const ModelArchitecture& a) {
  encoder = register_module("encoder", Encoder(a));
  rssm = register_module("rssm", Rssm(a));
  // The state classifier is drawn from the generator state the classifier was
  // drawn from: both start alike, and the generator ends where it would
  // without it, so no later draw (stage 1's) changes.
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  const at::Tensor before_classifier = generator.get_state();
  classifier = register_module("classifier", Classifier(a));
  if (a.state_classifier) {
    generator.set_state(before_classifier);
    state_classifier = register_module("state_classifier", Classifier(a));
  }
}

torch::Tensor normalise_views(const torch::Tensor& views_uint8) {
  return views_uint8.permute({0, 1, 4, 2, 3}).to(torch::kFloat32) / 255.0 - 0.5;
}

void load_weights(WorldModel& module, const Model& model) {
  torch::NoGradGuard no_grad;
  auto parameters = module->named_parameters();
  for (const auto& [name, tensor] : model.tensors) {
    torch::Tensor* parameter = parameters.find(name);
    if (parameter == nullptr) throw ModelFileError("torch module has no parameter '" + name + "'");
    const torch::Tensor source =
        torch::from_blob(const_cast<float*>(tensor.values.data()), tensor.shape, torch::kFloat32);
    if (!parameter->sizes().equals(source.sizes())) {
      throw ModelFileError("torch parameter '" + name + "' has another shape than the model's " +
                           shape_to_string(tensor.shape));
    }
    parameter->copy_(source);
  }
  if (parameters.size() != model.tensors.size()) {
    throw ModelFileError("torch module has " + std::to_string(parameters.size()) + " parameters, the model " +
                         std::to_string(model.tensors.size()));
  }
}

Model export_weights(WorldModel& module, const ModelMetadata& metadata) {
  Model model;
  model.metadata = metadata;
  for (const auto& item : module->named_parameters()) {
    const torch::Tensor values = item.value().detach().contiguous().to(torch::kCPU);
    Tensor tensor;
    tensor.shape.assign(values.sizes().begin(), values.sizes().end());
    tensor.values.assign(values.data_ptr<float>(), values.data_ptr<float>() + values.numel());
    model.tensors[item.key()] = std::move(tensor);
  }
  return model;
}

}  // namespace lsre::models::torch_reference
