// ModelArchitecture (see architecture.hpp).
#include "lsre/models/architecture.hpp"

namespace lsre::models {

int ModelArchitecture::conv_output_side(std::size_t layer) const {
  int side = image_size;
  for (std::size_t i = 0; i <= layer; ++i) side = (side - kernel) / stride + 1;
  return side;
}

int ModelArchitecture::encoder_features() const {
  const int side = conv_output_side(channels.size() - 1);
  return view_count() * channels.back() * side * side + ego_dim;
}

std::string ModelArchitecture::problem() const {
  // Upper bounds far above any real model keep every derived size inside int.
  constexpr int kMaxSize = 1 << 16;
  if (views.empty() || views.size() > 16) return "needs 1 to 16 views";
  if (image_size <= 0 || image_size > 4096) return "image_size must be in 1..4096";
  if (channels.size() > 16 || classifier_hidden.size() > 16) return "at most 16 conv and 16 classifier layers";
  for (int size : {kernel, stride, ego_dim, action_dim, embed, deter, stoch, hidden}) {
    if (size > kMaxSize) return "sizes must be at most " + std::to_string(kMaxSize);
  }
  for (int width : channels) {
    if (width > 4096) return "conv channels must be at most 4096";
  }
  for (int width : classifier_hidden) {
    if (width > kMaxSize) return "classifier widths must be at most " + std::to_string(kMaxSize);
  }
  if (channels.empty()) return "no conv layers";
  if (kernel <= 0 || stride <= 0) return "kernel and stride must be positive";
  for (int channel : channels) {
    if (channel <= 0) return "conv channels must be positive";
  }
  int side = image_size;
  for (std::size_t i = 0; i < channels.size(); ++i) {
    if (side < kernel) {
      return "image_size " + std::to_string(image_size) + " leaves a " + std::to_string(side) +
             "-pixel map before conv " + std::to_string(i + 1) + ", smaller than the kernel";
    }
    side = (side - kernel) / stride + 1;
  }
  if (ego_dim <= 0 || action_dim <= 0 || embed <= 0 || deter <= 0 || stoch <= 0 || hidden <= 0) {
    return "ego_dim, action_dim, embed, deter, stoch and hidden must be positive";
  }
  for (int width : classifier_hidden) {
    if (width <= 0) return "classifier widths must be positive";
  }
  return {};
}

std::vector<TensorSpec> inference_tensors(const ModelArchitecture& a) {
  std::vector<TensorSpec> tensors;
  auto linear = [&tensors](const std::string& name, int outputs, int inputs, bool bias = true) {
    tensors.push_back({name + ".weight", {outputs, inputs}});
    if (bias) tensors.push_back({name + ".bias", {outputs}});
  };
  int in_channels = 3;
  for (std::size_t i = 0; i < a.channels.size(); ++i) {
    const std::string name = "encoder.conv" + std::to_string(i + 1);
    tensors.push_back({name + ".weight", {a.channels[i], in_channels, a.kernel, a.kernel}});
    tensors.push_back({name + ".bias", {a.channels[i]}});
    in_channels = a.channels[i];
  }
  linear("encoder.embed", a.embed, a.encoder_features());
  linear("rssm.input", a.hidden, a.stoch + a.action_dim);
  linear("rssm.gru", 3 * a.deter, a.hidden + a.deter, /*bias=*/false);
  tensors.push_back({"rssm.gru_norm.weight", {3 * a.deter}});
  tensors.push_back({"rssm.gru_norm.bias", {3 * a.deter}});
  linear("rssm.prior_hidden", a.hidden, a.deter);
  linear("rssm.prior_out", 2 * a.stoch, a.hidden);
  linear("rssm.posterior_hidden", a.hidden, a.deter + a.embed);
  linear("rssm.posterior_out", 2 * a.stoch, a.hidden);
  int inputs = a.feature_size();
  for (std::size_t i = 0; i < a.classifier_hidden.size(); ++i) {
    linear("classifier.layer" + std::to_string(i + 1), a.classifier_hidden[i], inputs);
    inputs = a.classifier_hidden[i];
  }
  linear("classifier.layer" + std::to_string(a.classifier_hidden.size() + 1), 1, inputs);
  return tensors;
}

}  // namespace lsre::models
