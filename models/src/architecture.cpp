// ModelArchitecture (see architecture.hpp).
#include "lsre/models/architecture.hpp"

#include <cstdint>

namespace lsre::models {
namespace {

/// The first tensor with more than 2^30 values, in words; empty when none.
/// Counted in 64 bits: the per-size bounds of problem() still allow, say,
/// 4096 channels with a 2048-pixel kernel, and the engines index with int.
std::string tensor_too_large(const ModelArchitecture& a) {
  constexpr std::int64_t kMaxValues = std::int64_t{1} << 30;
  auto check = [](const std::string& name, std::int64_t rows, std::int64_t columns) -> std::string {
    if (rows * columns <= kMaxValues) return {};
    return name + " would hold " + std::to_string(rows * columns) + " values, more than 2^30";
  };
  std::int64_t in_channels = 3;
  std::int64_t side = a.image_size;
  for (std::size_t i = 0; i < a.channels.size(); ++i) {
    const std::string name = "encoder.conv" + std::to_string(i + 1) + ".weight";
    if (auto problem = check(name, a.channels[i], in_channels * a.kernel * a.kernel); !problem.empty()) return problem;
    in_channels = a.channels[i];
    side = (side - a.kernel) / a.stride + 1;
  }
  const std::int64_t features = static_cast<std::int64_t>(a.views.size()) * in_channels * side * side + a.ego_dim;
  const std::int64_t feature = a.deter + a.stoch;
  std::int64_t classifier_inputs = feature;
  std::string problem = check("encoder.embed.weight", a.embed, features);
  if (problem.empty()) problem = check("rssm.input.weight", a.hidden, a.stoch + a.action_dim);
  if (problem.empty()) problem = check("rssm.gru.weight", 3 * std::int64_t{a.deter}, a.hidden + a.deter);
  if (problem.empty()) problem = check("rssm.prior_hidden.weight", a.hidden, a.deter);
  if (problem.empty()) problem = check("rssm.posterior_hidden.weight", a.hidden, a.deter + a.embed);
  if (problem.empty()) problem = check("rssm.prior_out.weight", 2 * std::int64_t{a.stoch}, a.hidden);
  for (std::size_t i = 0; problem.empty() && i < a.classifier_hidden.size(); ++i) {
    problem = check("classifier.layer" + std::to_string(i + 1) + ".weight", a.classifier_hidden[i], classifier_inputs);
    classifier_inputs = a.classifier_hidden[i];
  }
  return problem;
}

}  // namespace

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
  // Upper bounds far above any real model; tensor_too_large() then bounds the
  // products, so that every derived size fits an int.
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
  return tensor_too_large(*this);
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
  const auto classifier = [&](const std::string& prefix) {
    int inputs = a.feature_size();
    for (std::size_t i = 0; i < a.classifier_hidden.size(); ++i) {
      linear(prefix + ".layer" + std::to_string(i + 1), a.classifier_hidden[i], inputs);
      inputs = a.classifier_hidden[i];
    }
    linear(prefix + ".layer" + std::to_string(a.classifier_hidden.size() + 1), 1, inputs);
  };
  classifier("classifier");
  if (a.state_classifier) classifier("state_classifier");
  return tensors;
}

}  // namespace lsre::models
