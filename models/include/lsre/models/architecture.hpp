// ModelArchitecture: the sizes of the LSRE model (docs/architecture.md section 4) and the
// list of tensors, with their names and shapes, that a model file must hold.
// The names are the libtorch parameter names of models/torch/, so a file
// exported by training loads here without renaming.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lsre::models {

struct ModelArchitecture {
  std::vector<std::string> views = {"front", "left", "right", "rear"};
  int image_size = 64;                            ///< square views, pixels per side
  std::vector<int> channels = {16, 32, 64, 128};  ///< conv stack, shared by the views
  int kernel = 4;
  int stride = 2;
  int ego_dim = 4;     ///< speed, longitudinal acceleration, yaw rate, steering angle
  int action_dim = 2;  ///< acceleration command, steering command
  int embed = 256;     ///< observation embedding
  int deter = 256;     ///< GRU state h
  int stoch = 32;      ///< Gaussian state z
  int hidden = 128;    ///< width of the RSSM's input projection and prior/posterior heads
  std::vector<int> classifier_hidden = {128, 128};
  /// A second classifier of the same shape for the risk state, learnt on the
  /// filter's posterior features alone; `classifier` then serves V_t's rollout
  /// only. Without it (the paper's design) one g serves both.
  bool state_classifier = false;

  /// Side of the square feature map after conv layer `layer` (valid padding).
  [[nodiscard]] int conv_output_side(std::size_t layer) const;
  /// Inputs of the embedding layer: the flattened maps of every view, then the ego state.
  [[nodiscard]] int encoder_features() const;
  /// Feature f = [h, z], the classifier's input.
  [[nodiscard]] int feature_size() const { return deter + stoch; }
  [[nodiscard]] int view_count() const { return static_cast<int>(views.size()); }

  /// Empty when the sizes make a model; otherwise what is wrong.
  [[nodiscard]] std::string problem() const;
};

struct TensorSpec {
  std::string name;
  std::vector<std::int64_t> shape;
};

/// Every tensor the engines need, in a fixed order.
std::vector<TensorSpec> inference_tensors(const ModelArchitecture& architecture);

}  // namespace lsre::models
