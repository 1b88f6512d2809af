// CpuEngine (see cpu_engine.hpp): weights and buffers carved from one arena;
// convs on ChannelLastConv, dense layers on Eigen's GEMV or PackedLinear,
// element-wise work as Eigen array expressions over plain arrays.
#include "lsre/models/cpu_engine.hpp"

#include "channel_last_conv.hpp"
#include "packed_linear.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <vector>

namespace lsre::models {
namespace {

using RowMajorMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vector = Eigen::VectorXf;

constexpr std::size_t kAlignment = 64;
constexpr float kLayerNormEpsilon = 1e-5F;  // torch::nn::LayerNorm's default

/// A dense layer: weight row-major [outputs][inputs], bias [outputs] or null;
/// layers run on batches also hold the packed form (packed.panels not null).
struct Linear {
  const float* weight = nullptr;
  const float* bias = nullptr;
  int outputs = 0;
  int inputs = 0;
  PackedLinear packed;
};

/// y (column-major [outputs][batch]) = W x + b for x column-major [inputs][batch].
/// One column: Eigen's GEMV (fastest measured). Several: the packed kernel,
/// which reads the weights once for all columns (2-2.5x Eigen's GEMM at 2-9);
/// only the rollout's layers run on batches, and they are packed at load.
void apply(const Linear& layer, const float* x, float* y, int batch) noexcept {
  if (batch > 1) {
    apply_packed(layer.packed, x, y, batch);
    return;
  }
  const Eigen::Map<const RowMajorMatrix> weight(layer.weight, layer.outputs, layer.inputs);
  Eigen::Map<Vector> output(y, layer.outputs);
  output.noalias() = weight * Eigen::Map<const Vector>(x, layer.inputs);
  if (layer.bias != nullptr) output += Eigen::Map<const Vector>(layer.bias, layer.outputs);
}

/// The layer cut to its first `rows` outputs (row-major weights and kPanelRows-row
/// panels both keep them first).
Linear first_rows(const Linear& layer, int rows) noexcept {
  Linear cut = layer;
  cut.outputs = rows;
  cut.packed.outputs = rows;
  cut.packed.panel_count = (rows + kPanelRows - 1) / kPanelRows;
  return cut;
}

using Array = Eigen::ArrayXf;

/// ELU in place as max(x, 0) + exp(min(x, 0)) - 1: every operation runs on
/// SIMD packets, where Eigen 3.4's select() and expm1() fall back to scalar
/// libm calls (17 % of a step). The absolute error stays below 1e-7.
void elu(float* values, std::size_t count) noexcept {
  Eigen::Map<Array> x(values, static_cast<Eigen::Index>(count));
  x = x.max(0.0F) + (x.min(0.0F).exp() - 1.0F);
}

float sigmoid(float x) noexcept { return 1.0F / (1.0F + std::exp(-x)); }

/// Copies column-major [a_rows][batch] and [b_rows][batch] into [a_rows + b_rows][batch].
void concatenate(const float* a, int a_rows, const float* b, int b_rows, float* out, int batch) noexcept {
  for (int column = 0; column < batch; ++column) {
    float* target = out + static_cast<std::ptrdiff_t>(column) * (a_rows + b_rows);
    std::memcpy(target, a + static_cast<std::ptrdiff_t>(column) * a_rows, sizeof(float) * a_rows);
    std::memcpy(target + a_rows, b + static_cast<std::ptrdiff_t>(column) * b_rows, sizeof(float) * b_rows);
  }
}

}  // namespace

struct CpuEngine::Weights {
  std::vector<ChannelLastConv> convs;
  Linear embed, input, gru, prior_hidden, prior_out, posterior_hidden, posterior_out;
  const float* gru_norm_weight = nullptr;
  const float* gru_norm_bias = nullptr;
  std::vector<Linear> classifier;
  std::vector<Linear> state_classifier;  ///< empty: the risk state uses `classifier`
};

struct CpuEngine::Buffers {
  float* image = nullptr;         ///< [view][row][column][3], normalised
  float* activation_a = nullptr;  ///< conv outputs, ping-pong
  float* activation_b = nullptr;
  float* encoder_input = nullptr;  ///< flattened maps (view-major) + ego
  float* concat = nullptr;         ///< [largest concatenated input][batch]
  float* hidden = nullptr;         ///< [hidden][batch]
  float* gates = nullptr;          ///< [3 deter][batch]
  float* head = nullptr;           ///< [2 stoch][batch]
  float* classifier_a = nullptr;   ///< [widest classifier layer][batch]
  float* classifier_b = nullptr;
};

namespace {

/// Everything the arena must hold, computed before it is created.
struct BufferSizes {
  std::size_t image, activation, encoder_input, concat, hidden, gates, head, classifier;
};

BufferSizes buffer_sizes(const ModelArchitecture& a, int max_batch) {
  BufferSizes sizes{};
  const auto views = static_cast<std::size_t>(a.view_count());
  const auto batch = static_cast<std::size_t>(max_batch);
  sizes.image = 3 * views * static_cast<std::size_t>(a.image_size * a.image_size);
  for (std::size_t i = 0; i < a.channels.size(); ++i) {
    const auto side = static_cast<std::size_t>(a.conv_output_side(i));
    sizes.activation = std::max(sizes.activation, static_cast<std::size_t>(a.channels[i]) * views * side * side);
  }
  sizes.encoder_input = static_cast<std::size_t>(a.encoder_features());
  const int widest_concat = std::max({a.stoch + a.action_dim, a.hidden + a.deter, a.deter + a.embed, a.feature_size()});
  sizes.concat = static_cast<std::size_t>(widest_concat) * batch;
  sizes.hidden = static_cast<std::size_t>(a.hidden) * batch;
  sizes.gates = static_cast<std::size_t>(3 * a.deter) * batch;
  sizes.head = static_cast<std::size_t>(2 * a.stoch) * batch;
  int widest = 1;
  for (int width : a.classifier_hidden) widest = std::max(widest, width);
  sizes.classifier = static_cast<std::size_t>(widest) * batch;
  return sizes;
}

std::size_t padded(std::size_t floats) { return (floats * sizeof(float) + kAlignment - 1) / kAlignment * kAlignment; }

/// The rollout runs these layers on batches: with max_batch > 1 they also get a
/// packed copy. The constructor packs the same layers; it checks at its end
/// that arena_size() counted exactly what it took.
bool runs_in_rollout(std::string_view tensor_name) {
  return tensor_name.starts_with("rssm.input.") || tensor_name.starts_with("rssm.gru.") ||
         tensor_name.starts_with("rssm.prior_") || tensor_name.starts_with("classifier.");
}

std::size_t arena_size(const Model& model, int max_batch) {
  std::size_t bytes = 0;
  for (const auto& [name, tensor] : model.tensors) {
    if (tensor.shape.size() == 4) {  // a conv: weight and bias packed together
      bytes += padded(packed_conv_floats(static_cast<int>(tensor.shape[0]), static_cast<int>(tensor.shape[1]),
                                         static_cast<int>(tensor.shape[2])));
      continue;
    }
    if (name.starts_with("encoder.conv")) continue;  // a conv's bias, inside the packed block
    bytes += padded(tensor.values.size());
    if (max_batch > 1 && tensor.shape.size() == 2 && runs_in_rollout(name)) {
      bytes += padded(static_cast<std::size_t>(
          packed_floats(static_cast<int>(tensor.shape[0]), static_cast<int>(tensor.shape[1]))));
    }
  }
  const BufferSizes s = buffer_sizes(model.metadata.architecture, max_batch);
  for (std::size_t floats : {s.image, s.activation, s.activation, s.encoder_input, s.concat, s.hidden, s.gates, s.head,
                             s.classifier, s.classifier}) {
    bytes += padded(floats);
  }
  return bytes;
}

}  // namespace

namespace {

/// Lays the model's weights and the engine's buffers out in the arena, in
/// the order the constructor asks for them.
class ArenaLayout {
 public:
  ArenaLayout(rt::FixedArena& arena, const Model& model) noexcept : arena_(arena), model_(model) {}

  float* take(std::size_t floats) {
    std::span<float> span = arena_.allocate_array<float>(floats, kAlignment);
    if (span.size() != floats) throw std::logic_error("CpuEngine: arena_size() left too little room");
    return span.data();
  }
  const float* copy(const std::string& name) {
    const Tensor& tensor = model_.tensor(name);
    float* target = take(tensor.values.size());
    std::copy(tensor.values.begin(), tensor.values.end(), target);
    return target;
  }
  Linear linear(const std::string& name, bool bias = true) {
    const Tensor& weight = model_.tensor(name + ".weight");
    return Linear{copy(name + ".weight"),
                  bias ? copy(name + ".bias") : nullptr,
                  static_cast<int>(weight.shape[0]),
                  static_cast<int>(weight.shape[1]),
                  {}};
  }
  /// A packed copy of `layer` for the batched products of the rollout.
  void pack(Linear& layer) {
    float* panels = take(static_cast<std::size_t>(packed_floats(layer.outputs, layer.inputs)));
    pack_weight(layer.weight, layer.outputs, layer.inputs, panels);
    layer.packed = {panels, layer.bias, layer.outputs, layer.inputs, (layer.outputs + kPanelRows - 1) / kPanelRows};
  }
  /// The encoder's conv layers, packed channel-last.
  std::vector<ChannelLastConv> convs(const ModelArchitecture& a) {
    std::vector<ChannelLastConv> convs;
    int in_channels = 3;
    int in_side = a.image_size;
    for (std::size_t i = 0; i < a.channels.size(); ++i) {
      const std::string name = "encoder.conv" + std::to_string(i + 1);
      ChannelLastConv conv;
      conv.in_channels = in_channels;
      conv.out_channels = a.channels[i];
      conv.in_side = in_side;
      conv.out_side = a.conv_output_side(i);
      conv.kernel = a.kernel;
      conv.stride = a.stride;
      float* packed = take(packed_conv_floats(a.channels[i], in_channels, a.kernel));
      pack_conv(model_.tensor(name + ".weight").values.data(), model_.tensor(name + ".bias").values.data(),
                conv.out_channels, in_channels, a.kernel, packed);
      conv.packed = packed;
      convs.push_back(conv);
      in_channels = a.channels[i];
      in_side = conv.out_side;
    }
    return convs;
  }

 private:
  rt::FixedArena& arena_;
  const Model& model_;
};

}  // namespace

CpuEngine::CpuEngine(const Model& model, int max_batch)
    : metadata_(model.metadata),
      max_batch_(std::max(1, max_batch)),
      arena_(arena_size(model, std::max(1, max_batch))),
      weights_(std::make_unique<Weights>()),
      buffers_(std::make_unique<Buffers>()) {
  if (max_batch > kMaxPackedBatch) {
    throw std::invalid_argument("CpuEngine: max_batch " + std::to_string(max_batch) + " exceeds " +
                                std::to_string(kMaxPackedBatch) + " (1 own plan + 8 counterfactual plans)");
  }
  const ModelArchitecture& a = metadata_.architecture;
  ArenaLayout layout(arena_, model);
  // The rollout's weights first and side by side: every rollout step reads all
  // of them, and together they only just fit the L2 cache (see FixedArena).
  Weights& w = *weights_;
  w.input = layout.linear("rssm.input");
  w.gru = layout.linear("rssm.gru", /*bias=*/false);
  w.gru_norm_weight = layout.copy("rssm.gru_norm.weight");
  w.gru_norm_bias = layout.copy("rssm.gru_norm.bias");
  w.prior_hidden = layout.linear("rssm.prior_hidden");
  w.prior_out = layout.linear("rssm.prior_out");
  for (std::size_t i = 0; i <= a.classifier_hidden.size(); ++i) {
    w.classifier.push_back(layout.linear("classifier.layer" + std::to_string(i + 1)));
  }
  if (max_batch_ > 1) {  // the rollout runs these layers on batches
    for (Linear* layer : {&w.input, &w.gru, &w.prior_hidden, &w.prior_out}) layout.pack(*layer);
    for (Linear& layer : w.classifier) layout.pack(layer);
  }
  w.convs = layout.convs(a);
  if (a.state_classifier) {
    for (std::size_t i = 0; i <= a.classifier_hidden.size(); ++i) {
      w.state_classifier.push_back(layout.linear("state_classifier.layer" + std::to_string(i + 1)));
    }
  }
  w.embed = layout.linear("encoder.embed");
  w.posterior_hidden = layout.linear("rssm.posterior_hidden");
  w.posterior_out = layout.linear("rssm.posterior_out");
  const BufferSizes s = buffer_sizes(a, max_batch_);
  Buffers& b = *buffers_;
  b.image = layout.take(s.image);
  b.activation_a = layout.take(s.activation);
  b.activation_b = layout.take(s.activation);
  b.encoder_input = layout.take(s.encoder_input);
  b.concat = layout.take(s.concat);
  b.hidden = layout.take(s.hidden);
  b.gates = layout.take(s.gates);
  b.head = layout.take(s.head);
  b.classifier_a = layout.take(s.classifier);
  b.classifier_b = layout.take(s.classifier);
  if (arena_.capacity() - arena_.used() >= kAlignment) {
    throw std::logic_error("CpuEngine: arena_size() counted " + std::to_string(arena_.capacity()) +
                           " bytes, the engine took " + std::to_string(arena_.used()));
  }
}

CpuEngine::~CpuEngine() = default;

void CpuEngine::normalise_ego(const float* raw, float* out) const noexcept {
  metadata_.normalisation.normalise_ego(raw, out);
}

void CpuEngine::normalise_action(const float* raw, float* out) const noexcept {
  metadata_.normalisation.normalise_action(raw, out);
}

void CpuEngine::encode(std::span<const std::uint8_t* const> views, const float* ego_normalised, float* embed) noexcept {
  const ModelArchitecture& a = architecture();
  const int view_count = a.view_count();
  const std::size_t plane = static_cast<std::size_t>(a.image_size) * a.image_size;
  Buffers& b = *buffers_;

  // uint8 RGB rows -> float [view][row][column][channel] in [-0.5, 0.5]: the same order, no transpose.
  for (int view = 0; view < view_count; ++view) {
    const std::uint8_t* pixels = views[static_cast<std::size_t>(view)];
    float* out = b.image + static_cast<std::size_t>(view) * plane * 3;
    for (std::size_t i = 0; i < plane * 3; ++i) out[i] = static_cast<float>(pixels[i]) * (1.0F / 255.0F) - 0.5F;
  }

  const float* input = b.image;
  float* output = b.activation_a;
  for (const ChannelLastConv& conv : weights_->convs) {
    run_conv(conv, input, view_count, output);
    elu(output, static_cast<std::size_t>(view_count) * conv.out_side * conv.out_side * conv.out_channels);
    input = output;
    output = output == b.activation_a ? b.activation_b : b.activation_a;
  }

  // [view][y][x][channel] -> [view][channel][y][x], as torch flattens, then the ego state.
  const ChannelLastConv& last = weights_->convs.back();
  const int channels = last.out_channels;
  const int out_plane = last.out_side * last.out_side;
  float* flat = b.encoder_input;
  for (int view = 0; view < view_count; ++view) {
    const float* maps = input + static_cast<std::size_t>(view) * out_plane * channels;
    for (int channel = 0; channel < channels; ++channel) {
      for (int pixel = 0; pixel < out_plane; ++pixel) *flat++ = maps[pixel * channels + channel];
    }
  }
  std::copy(ego_normalised, ego_normalised + a.ego_dim, flat);
  apply(weights_->embed, b.encoder_input, embed, 1);
  elu(embed, static_cast<std::size_t>(a.embed));
}

void CpuEngine::transition(const float* h, const float* z, const float* action_normalised, float* h_out,
                           int batch) noexcept {
  const ModelArchitecture& a = architecture();
  const Weights& w = *weights_;
  Buffers& b = *buffers_;
  const int deter = a.deter;

  concatenate(z, a.stoch, action_normalised, a.action_dim, b.concat, batch);
  apply(w.input, b.concat, b.hidden, batch);
  elu(b.hidden, static_cast<std::size_t>(a.hidden) * batch);
  concatenate(b.hidden, a.hidden, h, deter, b.concat, batch);
  apply(w.gru, b.concat, b.gates, batch);

  for (int column = 0; column < batch; ++column) {
    float* parts = b.gates + static_cast<std::ptrdiff_t>(column) * 3 * deter;
    const Eigen::Map<Vector> all(parts, 3 * deter);
    const float mean = all.mean();
    const float variance = (all.array() - mean).square().mean();
    const float scale = 1.0F / std::sqrt(variance + kLayerNormEpsilon);
    for (int i = 0; i < 3 * deter; ++i)
      parts[i] = (parts[i] - mean) * scale * w.gru_norm_weight[i] + w.gru_norm_bias[i];

    // Dreamer's gates: reset, candidate, update (biased towards keeping h).
    const Eigen::Map<const Array> previous(h + static_cast<std::ptrdiff_t>(column) * deter, deter);
    Eigen::Map<Array> next(h_out + static_cast<std::ptrdiff_t>(column) * deter, deter);
    // In place, without Eigen temporaries (they would allocate).
    Eigen::Map<Array> reset(parts, deter), candidate(parts + deter, deter), update(parts + 2 * deter, deter);
    reset = reset.logistic();
    candidate = (reset * candidate).tanh();
    update = (update - 1.0F).logistic();
    next = update * candidate + (1.0F - update) * previous;
  }
}

namespace {

/// The Gaussian head's outputs [2 stoch][batch] -> mean and std = 2 sigmoid(x / 2) + 0.1.
void split_gaussian(const float* head, int stoch, int batch, float* mean_out, float* std_out) noexcept {
  for (int column = 0; column < batch; ++column) {
    const float* source = head + static_cast<std::ptrdiff_t>(column) * 2 * stoch;
    std::copy(source, source + stoch, mean_out + static_cast<std::ptrdiff_t>(column) * stoch);
    if (std_out != nullptr) {
      for (int i = 0; i < stoch; ++i) {
        std_out[static_cast<std::ptrdiff_t>(column) * stoch + i] = 2.0F * sigmoid(source[stoch + i] / 2.0F) + 0.1F;
      }
    }
  }
}

}  // namespace

void CpuEngine::prior(const float* h, float* mean_out, float* std_out, int batch) noexcept {
  const ModelArchitecture& a = architecture();
  Buffers& b = *buffers_;
  apply(weights_->prior_hidden, h, b.hidden, batch);
  elu(b.hidden, static_cast<std::size_t>(a.hidden) * batch);
  if (std_out == nullptr) {  // the rollout: the head's std rows are not needed
    apply(first_rows(weights_->prior_out, a.stoch), b.hidden, mean_out, batch);
    return;
  }
  apply(weights_->prior_out, b.hidden, b.head, batch);
  split_gaussian(b.head, a.stoch, batch, mean_out, std_out);
}

void CpuEngine::posterior(const float* h, const float* embed, float* mean_out, float* std_out) noexcept {
  const ModelArchitecture& a = architecture();
  Buffers& b = *buffers_;
  concatenate(h, a.deter, embed, a.embed, b.concat, 1);
  apply(weights_->posterior_hidden, b.concat, b.hidden, 1);
  elu(b.hidden, static_cast<std::size_t>(a.hidden));
  apply(weights_->posterior_out, b.hidden, b.head, 1);
  split_gaussian(b.head, a.stoch, 1, mean_out, std_out);
}

void CpuEngine::margin(const float* h, const float* z, float* g_out, int batch) noexcept {
  run_classifier(false, h, z, g_out, batch);
}

void CpuEngine::state_margin(const float* h, const float* z, float* g_out) noexcept {
  run_classifier(true, h, z, g_out, 1);
}

void CpuEngine::run_classifier(bool for_state, const float* h, const float* z, float* g_out, int batch) noexcept {
  const std::vector<Linear>& own = weights_->state_classifier;
  const std::vector<Linear>& layers = for_state && !own.empty() ? own : weights_->classifier;
  const ModelArchitecture& a = architecture();
  Buffers& b = *buffers_;
  concatenate(h, a.deter, z, a.stoch, b.concat, batch);
  const float* input = b.concat;
  float* output = b.classifier_a;
  for (std::size_t i = 0; i + 1 < layers.size(); ++i) {
    apply(layers[i], input, output, batch);
    elu(output, static_cast<std::size_t>(layers[i].outputs) * batch);
    input = output;
    output = output == b.classifier_a ? b.classifier_b : b.classifier_a;
  }
  apply(layers.back(), input, g_out, batch);
}

}  // namespace lsre::models
