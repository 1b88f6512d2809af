// CudaEngine (see cuda_engine.hpp): weights uploaded once in the CPU engine's
// layouts, the step recorded once into a CUDA graph, replayed each tick.
#include <cuda_runtime.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <cstring>
#include <vector>

#include "cuda_check.hpp"
#include "kernels.cuh"
#include "conv_layout.hpp"
#include "lsre/models/cuda_engine.hpp"

namespace lsre::models {
namespace {

constexpr int kMaxBatch = 9;

struct DeviceLinear {
  const float* weight = nullptr;
  const float* bias = nullptr;
  int outputs = 0;
  int inputs = 0;
};

struct DeviceConv {
  const float* weight = nullptr;
  const float* bias = nullptr;
  cuda::ConvShape shape{};
};

/// Host-side staging of the weights, uploaded with one copy.
class WeightPack {
 public:
  std::size_t add(const std::vector<float>& values) {
    const std::size_t offset = floats_.size();
    floats_.insert(floats_.end(), values.begin(), values.end());
    floats_.resize((floats_.size() + 63) / 64 * 64);  // 256-byte aligned tensors
    return offset;
  }
  [[nodiscard]] const std::vector<float>& floats() const noexcept { return floats_; }

 private:
  std::vector<float> floats_;
};

}  // namespace

struct CudaEngine::State {
  ModelArchitecture architecture;
  int batch = 1;
  int horizon = 0;
  float gamma = 1.0F;
  std::string device_name;
  char last_error[256] = {};  // written without allocating, inside a tick
  cudaStream_t stream = nullptr;
  cudaGraphExec_t graph = nullptr;
  cudaEvent_t started = nullptr, finished = nullptr;

  float* weights = nullptr;  // every weight, one allocation
  std::vector<DeviceConv> convs;
  DeviceLinear embed, input, gru, prior_hidden, prior_out, posterior_hidden, posterior_out;
  const float* gru_norm_weight = nullptr;
  const float* gru_norm_bias = nullptr;
  std::vector<DeviceLinear> classifier;
  std::vector<DeviceLinear> state_classifier;  // empty: the risk state uses `classifier`

  // Device buffers, one allocation.
  float* device = nullptr;
  std::uint8_t* pixels = nullptr;
  float *image, *activation_a, *activation_b, *encoder_input, *embedding, *ego, *action, *rollout_actions;
  float *h, *h_next, *z, *concat, *hidden, *gates, *head, *classifier_a, *classifier_b;
  float *margin, *rollout_margin, *rollout_h, *rollout_h_next, *rollout_z, *margins, *sums, *values;
  int* finite = nullptr;

  // Pinned host staging: what a tick uploads and downloads.
  std::uint8_t* host_pixels = nullptr;
  float* host_inputs = nullptr;   // ego, action, rollout actions
  float* host_outputs = nullptr;  // margin, values[batch], finite (as float)
  std::size_t pixel_bytes = 0;
  std::size_t input_floats = 0;

  ~State() {
    if (graph != nullptr) cudaGraphExecDestroy(graph);
    if (started != nullptr) cudaEventDestroy(started);
    if (finished != nullptr) cudaEventDestroy(finished);
    if (stream != nullptr) cudaStreamDestroy(stream);
    cudaFree(weights);
    cudaFree(device);
    cudaFree(pixels);
    cudaFreeHost(host_pixels);
    cudaFreeHost(host_inputs);
    cudaFreeHost(host_outputs);
  }

  void upload_weights(const Model& model);
  void allocate_buffers();
  void record_step();
  void record_transition(const float* h_in, const float* z_in, const float* actions, float* h_out, int columns);
  void record_margin(const std::vector<DeviceLinear>& layers, const float* h_in, const float* z_in, float* g_out,
                     int columns);
  void record_linear(const DeviceLinear& layer, const float* x, float* y, int columns, bool elu);
};

void CudaEngine::State::upload_weights(const Model& model) {
  const ModelArchitecture& a = architecture;
  WeightPack pack;
  struct Pending {
    DeviceLinear* layer;
    std::size_t weight, bias;
    bool has_bias;
  };
  std::vector<Pending> linears;
  std::vector<std::pair<std::size_t, std::size_t>> conv_offsets;
  int in_channels = 3;
  int in_side = a.image_size;
  for (std::size_t i = 0; i < a.channels.size(); ++i) {
    const std::string name = "encoder.conv" + std::to_string(i + 1);
    const Tensor& weight = model.tensor(name + ".weight");
    std::vector<float> rearranged(weight.values.size());
    rearrange_conv_weight(weight.values.data(), a.channels[i], in_channels, a.kernel, rearranged.data());
    conv_offsets.emplace_back(pack.add(rearranged), pack.add(model.tensor(name + ".bias").values));
    DeviceConv conv;
    conv.shape = {a.view_count(), in_channels, a.channels[i], in_side, a.conv_output_side(i), a.kernel, a.stride};
    convs.push_back(conv);
    in_channels = a.channels[i];
    in_side = a.conv_output_side(i);
  }
  const auto linear = [&](DeviceLinear& layer, const std::string& name, bool bias) {
    const Tensor& weight = model.tensor(name + ".weight");
    layer.outputs = static_cast<int>(weight.shape[0]);
    layer.inputs = static_cast<int>(weight.shape[1]);
    linears.push_back({&layer, pack.add(weight.values), bias ? pack.add(model.tensor(name + ".bias").values) : 0, bias});
  };
  linear(embed, "encoder.embed", true);
  linear(input, "rssm.input", true);
  linear(gru, "rssm.gru", false);
  linear(prior_hidden, "rssm.prior_hidden", true);
  linear(prior_out, "rssm.prior_out", true);
  linear(posterior_hidden, "rssm.posterior_hidden", true);
  linear(posterior_out, "rssm.posterior_out", true);
  classifier.resize(a.classifier_hidden.size() + 1);
  for (std::size_t i = 0; i < classifier.size(); ++i) {
    linear(classifier[i], "classifier.layer" + std::to_string(i + 1), true);
  }
  if (a.state_classifier) {
    state_classifier.resize(classifier.size());
    for (std::size_t i = 0; i < state_classifier.size(); ++i) {
      linear(state_classifier[i], "state_classifier.layer" + std::to_string(i + 1), true);
    }
  }
  const std::size_t norm_weight = pack.add(model.tensor("rssm.gru_norm.weight").values);
  const std::size_t norm_bias = pack.add(model.tensor("rssm.gru_norm.bias").values);

  const std::vector<float>& floats = pack.floats();
  cuda::check(cudaMalloc(&weights, floats.size() * sizeof(float)), "cudaMalloc(weights)");
  cuda::check(cudaMemcpy(weights, floats.data(), floats.size() * sizeof(float), cudaMemcpyHostToDevice),
              "cudaMemcpy(weights)");
  for (std::size_t i = 0; i < convs.size(); ++i) {
    convs[i].weight = weights + conv_offsets[i].first;
    convs[i].bias = weights + conv_offsets[i].second;
  }
  for (const Pending& pending : linears) {
    pending.layer->weight = weights + pending.weight;
    pending.layer->bias = pending.has_bias ? weights + pending.bias : nullptr;
  }
  gru_norm_weight = weights + norm_weight;
  gru_norm_bias = weights + norm_bias;
}

void CudaEngine::State::allocate_buffers() {
  const ModelArchitecture& a = architecture;
  const auto views = static_cast<std::size_t>(a.view_count());
  const std::size_t plane = static_cast<std::size_t>(a.image_size) * a.image_size;
  std::size_t activation = 0;
  for (const DeviceConv& conv : convs) {
    activation = std::max(activation, views * conv.shape.out_side * conv.shape.out_side * conv.shape.out_channels);
  }
  int widest = std::max({a.hidden, a.embed});
  for (const int width : a.classifier_hidden) widest = std::max(widest, width);
  const auto b = static_cast<std::size_t>(batch);
  const std::size_t concat_rows = static_cast<std::size_t>(
      std::max({a.stoch + a.action_dim, a.hidden + a.deter, a.deter + a.embed, a.deter + a.stoch}));
  struct Slot {
    float** pointer;
    std::size_t floats;
  };
  input_floats = a.ego_dim + a.action_dim + static_cast<std::size_t>(horizon) * b * a.action_dim;
  const std::vector<Slot> slots = {
      {&image, views * plane * 3},
      {&activation_a, activation},
      {&activation_b, activation},
      {&encoder_input, static_cast<std::size_t>(a.encoder_features())},
      {&embedding, static_cast<std::size_t>(a.embed)},
      {&ego, input_floats},  // ego, then action, then rollout actions: one upload
      {&h, static_cast<std::size_t>(a.deter)},
      {&h_next, static_cast<std::size_t>(a.deter)},
      {&z, static_cast<std::size_t>(a.stoch)},
      {&concat, concat_rows * b},
      {&hidden, static_cast<std::size_t>(widest) * b},
      {&gates, 3 * static_cast<std::size_t>(a.deter) * b},
      {&head, 2 * static_cast<std::size_t>(a.stoch) * b},
      {&classifier_a, static_cast<std::size_t>(widest) * b},
      {&classifier_b, static_cast<std::size_t>(widest) * b},
      {&rollout_h, static_cast<std::size_t>(a.deter) * b},
      {&rollout_h_next, static_cast<std::size_t>(a.deter) * b},
      {&rollout_z, static_cast<std::size_t>(a.stoch) * b},
      {&margins, b},
      {&rollout_margin, 1},
      {&sums, b},
      {&margin, 1 + b + 1},  // margin, values[batch], finite: one download
  };
  std::size_t total = 0;
  for (const Slot& slot : slots) total += (slot.floats + 63) / 64 * 64;
  cuda::check(cudaMalloc(&device, total * sizeof(float)), "cudaMalloc(buffers)");
  cuda::check(cudaMemset(device, 0, total * sizeof(float)), "cudaMemset(buffers)");
  std::size_t offset = 0;
  for (const Slot& slot : slots) {
    *slot.pointer = device + offset;
    offset += (slot.floats + 63) / 64 * 64;
  }
  action = ego + a.ego_dim;
  rollout_actions = action + a.action_dim;
  values = margin + 1;
  finite = reinterpret_cast<int*>(margin + 1 + b);
  pixel_bytes = views * plane * 3;
  cuda::check(cudaMalloc(&pixels, pixel_bytes), "cudaMalloc(pixels)");
  cuda::check(cudaMallocHost(&host_pixels, pixel_bytes), "cudaMallocHost(pixels)");
  cuda::check(cudaMallocHost(&host_inputs, input_floats * sizeof(float)), "cudaMallocHost(inputs)");
  cuda::check(cudaMallocHost(&host_outputs, (2 + b) * sizeof(float)), "cudaMallocHost(outputs)");
}

void CudaEngine::State::record_linear(const DeviceLinear& layer, const float* x, float* y, int columns, bool elu) {
  cuda::launch_linear(layer.weight, layer.bias, x, y, layer.outputs, layer.inputs, columns, elu, stream);
}

void CudaEngine::State::record_transition(const float* h_in, const float* z_in, const float* actions, float* h_out,
                                          int columns) {
  const ModelArchitecture& a = architecture;
  cuda::launch_concatenate(z_in, a.stoch, actions, a.action_dim, concat, columns, stream);
  record_linear(input, concat, hidden, columns, true);
  cuda::launch_concatenate(hidden, a.hidden, h_in, a.deter, concat, columns, stream);
  record_linear(gru, concat, gates, columns, false);
  cuda::launch_gru_gates(gates, gru_norm_weight, gru_norm_bias, h_in, h_out, a.deter, columns, stream);
}

void CudaEngine::State::record_margin(const std::vector<DeviceLinear>& layers, const float* h_in, const float* z_in,
                                      float* g_out, int columns) {
  const ModelArchitecture& a = architecture;
  cuda::launch_concatenate(h_in, a.deter, z_in, a.stoch, concat, columns, stream);
  const float* x = concat;
  float* y = classifier_a;
  for (std::size_t i = 0; i + 1 < layers.size(); ++i) {
    record_linear(layers[i], x, y, columns, true);
    x = y;
    y = y == classifier_a ? classifier_b : classifier_a;
  }
  record_linear(layers.back(), x, g_out, columns, false);
}

void CudaEngine::State::record_step() {
  const ModelArchitecture& a = architecture;
  cudaGraph_t captured = nullptr;
  cuda::check(cudaStreamBeginCapture(stream, cudaStreamCaptureModeThreadLocal), "cudaStreamBeginCapture");
  // The one upload.
  cudaMemcpyAsync(pixels, host_pixels, pixel_bytes, cudaMemcpyHostToDevice, stream);
  cudaMemcpyAsync(ego, host_inputs, input_floats * sizeof(float), cudaMemcpyHostToDevice, stream);
  // Encoder.
  cuda::launch_normalise_views(pixels, image, static_cast<int>(pixel_bytes), stream);
  const float* maps = image;
  float* out = activation_a;
  for (const DeviceConv& conv : convs) {
    cuda::launch_conv_elu(conv.shape, conv.weight, conv.bias, maps, out, stream);
    maps = out;
    out = out == activation_a ? activation_b : activation_a;
  }
  const cuda::ConvShape& last = convs.back().shape;
  cuda::launch_flatten_maps(maps, last.views, last.out_channels, last.out_side, ego, a.ego_dim, encoder_input, stream);
  record_linear(embed, encoder_input, embedding, 1, true);
  // Filter: transition, posterior, margin.
  record_transition(h, z, action, h_next, 1);
  cudaMemcpyAsync(h, h_next, a.deter * sizeof(float), cudaMemcpyDeviceToDevice, stream);
  cuda::launch_concatenate(h, a.deter, embedding, a.embed, concat, 1, stream);
  record_linear(posterior_hidden, concat, hidden, 1, true);
  record_linear(posterior_out, hidden, head, 1, false);
  cuda::launch_gaussian_mean(head, z, a.stoch, 1, stream);
  record_margin(state_classifier.empty() ? classifier : state_classifier, h, z, margin, 1);
  // Rollout: every column from the posterior, K steps of the prior. V_t's
  // first term is the rollout classifier's margin now (the state's own only
  // when the model has one classifier).
  const float* margin_now = margin;
  if (!state_classifier.empty()) {
    record_margin(classifier, h, z, rollout_margin, 1);
    margin_now = rollout_margin;
  }
  cuda::launch_broadcast_column(h, a.deter, rollout_h, batch, stream);
  cuda::launch_broadcast_column(z, a.stoch, rollout_z, batch, stream);
  cuda::launch_broadcast_column(margin_now, 1, margins, batch, stream);
  cuda::launch_accumulate(margins, sums, 1.0F, true, batch, stream);
  float discount = 1.0F, discount_sum = 1.0F;
  for (int step = 0; step < horizon; ++step) {
    const float* actions = rollout_actions + static_cast<std::size_t>(step) * batch * a.action_dim;
    record_transition(rollout_h, rollout_z, actions, rollout_h_next, batch);
    cudaMemcpyAsync(rollout_h, rollout_h_next, static_cast<std::size_t>(a.deter) * batch * sizeof(float),
                    cudaMemcpyDeviceToDevice, stream);
    record_linear(prior_hidden, rollout_h, hidden, batch, true);
    record_linear(prior_out, hidden, head, batch, false);
    cuda::launch_gaussian_mean(head, rollout_z, a.stoch, batch, stream);
    record_margin(classifier, rollout_h, rollout_z, margins, batch);
    discount *= gamma;
    discount_sum += discount;
    cuda::launch_accumulate(margins, sums, discount, false, batch, stream);
  }
  cuda::launch_scale(sums, values, 1.0F / discount_sum, batch, stream);
  cuda::launch_all_finite(h, a.deter, z, a.stoch, finite, stream);
  // The one download.
  cudaMemcpyAsync(host_outputs, margin, (2 + static_cast<std::size_t>(batch)) * sizeof(float), cudaMemcpyDeviceToHost,
                  stream);
  // A launch or copy that failed during the capture shows here, before the capture ends.
  const cudaError_t recorded = cudaGetLastError();
  const cudaError_t ended = cudaStreamEndCapture(stream, &captured);
  cuda::check(recorded, "recording the step (a kernel launch or copy inside the capture)");
  cuda::check(ended, "cudaStreamEndCapture");
  const cudaError_t instantiated = cudaGraphInstantiate(&graph, captured, 0);
  cudaGraphDestroy(captured);
  cuda::check(instantiated, "cudaGraphInstantiate");
}

CudaEngine::CudaEngine(const Model& model, int batch, int horizon) : state_(std::make_unique<State>()) {
  if (batch < 1 || batch > kMaxBatch) throw std::invalid_argument("CudaEngine: batch must be 1..9");
  if (horizon < 0) throw std::invalid_argument("CudaEngine: horizon must not be negative");
  if (const auto problem = cuda_device_problem()) throw CudaError("CudaEngine: " + *problem);
  State& s = *state_;
  s.architecture = model.metadata.architecture;
  s.batch = batch;
  s.horizon = horizon;
  s.gamma = model.metadata.gamma;
  cudaDeviceProp properties{};
  cuda::check(cudaGetDeviceProperties(&properties, 0), "cudaGetDeviceProperties");
  s.device_name = std::string("cuda (") + properties.name + ")";
  cuda::check(cudaStreamCreateWithFlags(&s.stream, cudaStreamNonBlocking), "cudaStreamCreate");
  cuda::check(cudaEventCreate(&s.started), "cudaEventCreate");
  cuda::check(cudaEventCreate(&s.finished), "cudaEventCreate");
  s.upload_weights(model);
  s.allocate_buffers();
  // The uploads and the clearing ran on the legacy stream, which the graph's
  // non-blocking stream does not wait for.
  cuda::check(cudaDeviceSynchronize(), "cudaDeviceSynchronize (after the upload)");
  s.record_step();
  // One replay now, so that the first tick does not pay for lazy initialisation.
  cuda::check(cudaGraphLaunch(s.graph, s.stream), "cudaGraphLaunch (warm-up)");
  cuda::check(cudaStreamSynchronize(s.stream), "cudaStreamSynchronize (warm-up)");
  cuda::check(cudaGetLastError(), "the warm-up step");
  reset();
}

CudaEngine::~CudaEngine() = default;

namespace {

/// Records the failure of `call` in `out` (no allocation) and returns false.
bool failed(const char* call, cudaError_t status, char (&out)[256]) noexcept {
  std::snprintf(out, sizeof(out), "%s: %s", call, cudaGetErrorString(status));
  return false;
}

}  // namespace

void CudaEngine::reset() noexcept {
  State& s = *state_;
  cudaError_t status = cudaMemsetAsync(s.h, 0, s.architecture.deter * sizeof(float), s.stream);
  if (status == cudaSuccess) status = cudaMemsetAsync(s.z, 0, s.architecture.stoch * sizeof(float), s.stream);
  if (status == cudaSuccess) status = cudaStreamSynchronize(s.stream);
  // A failure here shows again, and is reported, at the next step.
  if (status != cudaSuccess) (void)failed("CudaEngine::reset", status, s.last_error);
}

bool CudaEngine::step(const AcceleratedStepInput& in, AcceleratedStepOutput& out) noexcept {
  State& s = *state_;
  const ModelArchitecture& a = s.architecture;
  if (in.views.size() != static_cast<std::size_t>(a.view_count()) || in.ego == nullptr || in.action == nullptr ||
      (s.horizon > 0 && in.rollout_actions == nullptr)) {
    std::snprintf(s.last_error, sizeof(s.last_error), "CudaEngine::step: missing inputs");
    return false;
  }
  const std::size_t view_bytes = s.pixel_bytes / static_cast<std::size_t>(a.view_count());
  for (std::size_t view = 0; view < in.views.size(); ++view) {
    std::memcpy(s.host_pixels + view * view_bytes, in.views[view], view_bytes);
  }
  std::memcpy(s.host_inputs, in.ego, a.ego_dim * sizeof(float));
  std::memcpy(s.host_inputs + a.ego_dim, in.action, a.action_dim * sizeof(float));
  if (s.horizon > 0) {
    std::memcpy(s.host_inputs + a.ego_dim + a.action_dim, in.rollout_actions,
                static_cast<std::size_t>(s.horizon) * s.batch * a.action_dim * sizeof(float));
  }
  cudaError_t status = cudaEventRecord(s.started, s.stream);
  if (status != cudaSuccess) return failed("cudaEventRecord", status, s.last_error);
  status = cudaGraphLaunch(s.graph, s.stream);
  if (status != cudaSuccess) return failed("cudaGraphLaunch", status, s.last_error);
  status = cudaEventRecord(s.finished, s.stream);
  if (status != cudaSuccess) return failed("cudaEventRecord", status, s.last_error);
  status = cudaStreamSynchronize(s.stream);
  if (status != cudaSuccess) return failed("cudaStreamSynchronize (the step)", status, s.last_error);
  cudaEventElapsedTime(&out.device_ms, s.started, s.finished);
  out.margin = s.host_outputs[0];
  out.value = s.host_outputs[1];
  for (int column = 1; column < s.batch; ++column) out.counterfactual_values[column - 1] = s.host_outputs[1 + column];
  int finite = 0;
  std::memcpy(&finite, s.host_outputs + 1 + s.batch, sizeof(int));
  out.state_finite = finite == 1;
  return true;
}

int CudaEngine::batch() const noexcept { return state_->batch; }
int CudaEngine::horizon() const noexcept { return state_->horizon; }
std::string_view CudaEngine::name() const noexcept { return state_->device_name; }
std::string_view CudaEngine::last_error() const noexcept { return state_->last_error; }

std::optional<std::string> cuda_device_problem() {
  int count = 0;
  const cudaError_t status = cudaGetDeviceCount(&count);
  if (status != cudaSuccess) return std::string("no usable CUDA device (") + cudaGetErrorString(status) + ")";
  if (count == 0) return std::string("no CUDA device");
  return std::nullopt;
}

}  // namespace lsre::models
