// The pixel probe (see pixel_probe.hpp).
#include "lsre/train/pixel_probe.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <stdexcept>

#include "lsre/dataset/splits.hpp"
#include "lsre/models/torch/world_model.hpp"
#include "lsre/train/frame_cache.hpp"
#include "lsre/train/observed_labels.hpp"
#include "lsre/train/sequence_loader.hpp"
#include "lsre/train/world_model_stage.hpp"

namespace lsre::train {
namespace {

/// The model's conv stack on two frames of each view, then one hidden layer
/// over all views and the ego state, to one logit (positive: unsafe).
class ProbeNetImpl : public torch::nn::Module {
 public:
  explicit ProbeNetImpl(const models::ModelArchitecture& a) {
    int in_channels = 6;
    for (std::size_t i = 0; i < a.channels.size(); ++i) {
      convs_.push_back(register_module(
          "conv" + std::to_string(i + 1),
          torch::nn::Conv2d(torch::nn::Conv2dOptions(in_channels, a.channels[i], a.kernel).stride(a.stride))));
      in_channels = a.channels[i];
    }
    hidden_ = register_module("hidden", torch::nn::Linear(a.encoder_features(), a.embed));
    out_ = register_module("out", torch::nn::Linear(a.embed, 1));
  }

  /// pixels [N, V, 6, H, W], ego [N, ego_dim] -> logit [N]
  torch::Tensor forward(const torch::Tensor& pixels, const torch::Tensor& ego) {
    const auto count = pixels.size(0);
    torch::Tensor x = pixels.flatten(0, 1).contiguous(torch::MemoryFormat::ChannelsLast);
    for (auto& conv : convs_) x = torch::elu(conv->forward(x));
    x = x.reshape({count, -1});
    return out_->forward(torch::elu(hidden_->forward(torch::cat({x, ego}, 1)))).squeeze(1);
  }

 private:
  std::vector<torch::nn::Conv2d> convs_;
  torch::nn::Linear hidden_{nullptr}, out_{nullptr};
};
TORCH_MODULE(ProbeNet);

/// A frame the probe sees: which clip, which frame, and its label.
struct ProbeFrame {
  std::size_t clip = 0;
  int frame = 0;
  bool unsafe = false;
};

/// Frames t and t - gap of every view, normalised, as [N, V, 6, H, W], with the normalised ego state.
std::pair<torch::Tensor, torch::Tensor> probe_inputs(const FrameCache& cache, const models::ModelArchitecture& a,
                                                     const models::Normalisation& normalisation,
                                                     const std::vector<ProbeFrame>& frames, std::size_t first,
                                                     std::size_t count, int gap) {
  const auto n = static_cast<std::int64_t>(count);
  torch::Tensor now = torch::empty({n, a.view_count(), a.image_size, a.image_size, 3}, torch::kUInt8);
  torch::Tensor before = torch::empty_like(now);
  torch::Tensor ego = torch::empty({n, a.ego_dim});
  std::vector<float> action(static_cast<std::size_t>(a.action_dim));
  for (std::size_t i = 0; i < count; ++i) {
    const ProbeFrame& f = frames[first + i];
    const CachedClip& clip = cache.clips()[f.clip];
    std::memcpy(now[static_cast<std::int64_t>(i)].data_ptr(), cache.frame(clip.first_frame + f.frame),
                cache.frame_bytes());
    std::memcpy(before[static_cast<std::int64_t>(i)].data_ptr(),
                cache.frame(clip.first_frame + std::max(0, f.frame - gap)), cache.frame_bytes());
    normalised_ego_and_action(clip, f.frame, 1, normalisation, ego[static_cast<std::int64_t>(i)].data_ptr<float>(),
                              action.data());
  }
  using models::torch_reference::normalise_views;
  return {torch::cat({normalise_views(now), normalise_views(before)}, 2), ego};
}

struct Counts {
  long frames = 0, unsafe = 0, hits = 0, right = 0, safe = 0, false_alarms = 0;
  void add(bool truth, bool flagged) {
    ++frames;
    right += truth == flagged ? 1 : 0;
    if (truth) {
      ++unsafe;
      hits += flagged ? 1 : 0;
    } else {
      ++safe;
      false_alarms += flagged ? 1 : 0;
    }
  }
  [[nodiscard]] nlohmann::json json() const {
    const auto ratio = [](long a, long b) { return b > 0 ? nlohmann::json(static_cast<double>(a) / b) : nullptr; };
    return {{"frames", frames},
            {"accuracy", ratio(right, frames)},
            {"recall", ratio(hits, unsafe)},
            {"false_alarm_rate", ratio(false_alarms, safe)},
            {"always_safe_accuracy", ratio(safe, frames)}};
  }
};

}  // namespace

nlohmann::json run_probe(const ProbeOptions& options, const ProbeObserver& observer) {
  const models::ModelArchitecture& a = options.architecture;
  at::set_num_threads(options.threads);
  torch::manual_seed(options.seed);
  if (options.scored_split != "val" && options.scored_split != "test") {
    throw std::invalid_argument("probe: scored split '" + options.scored_split +
                                "': name val, or test of a development dataset");
  }
  if (options.frame_gap < 0) {
    throw std::invalid_argument("probe: frame gap " + std::to_string(options.frame_gap) +
                                ": the second frame is t minus the gap, so it must be 0 or more");
  }
  const dataset::DatasetSplits splits = dataset::load_splits(options.dataset);
  const std::vector<std::string>& scored = options.scored_split == "val" ? splits.all.val : splits.all.test;
  std::vector<std::string> names = splits.all.train;
  names.insert(names.end(), scored.begin(), scored.end());
  const FrameCache cache(
      options.dataset, names,
      frame_cache_options(a.views, a.image_size, options.dbc_path, options.threads, observer.on_cache));

  std::vector<std::size_t> train_clips;
  std::vector<ProbeFrame> train, scored_frames;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const CachedClip& clip = cache.clips()[c];
    if (c < splits.all.train.size()) {
      train_clips.push_back(c);
      const std::vector<std::optional<bool>> labels = observed_labels(clip.labels);
      for (int t = 0; t < clip.meta.frames; ++t) {
        if (labels[static_cast<std::size_t>(t)]) train.push_back({c, t, *labels[static_cast<std::size_t>(t)]});
      }
    } else {
      for (int t = 0; t < clip.meta.frames; ++t) {
        const auto& truth = clip.labels[static_cast<std::size_t>(t)].gt_unsafe;
        if (truth) scored_frames.push_back({c, t, *truth});
      }
    }
  }
  const auto unsafe_count = std::count_if(train.begin(), train.end(), [](const ProbeFrame& f) { return f.unsafe; });
  if (unsafe_count == 0 || unsafe_count == static_cast<long>(train.size())) {
    throw std::runtime_error("probe: the training labels hold one class only (run lsre label)");
  }
  if (scored_frames.empty()) {
    throw std::runtime_error("probe: no " + options.scored_split + " frame of " + options.dataset +
                             " has a ground truth (gt_unsafe) to score against: does its splits.json list " +
                             options.scored_split + " clips?");
  }
  const double count = static_cast<double>(train.size());
  const auto unsafe_weight = static_cast<float>(count / (2.0 * static_cast<double>(unsafe_count)));
  const auto safe_weight = static_cast<float>(count / (2.0 * (count - static_cast<double>(unsafe_count))));
  const models::Normalisation normalisation = normalisation_of(cache, train_clips);

  ProbeNet net(a);
  use_channels_last(*net);
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(options.learning_rate));
  std::mt19937_64 random(options.seed);
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    std::shuffle(train.begin(), train.end(), random);
    double loss_sum = 0.0;
    long batches = 0;
    for (std::size_t first = 0; first < train.size(); first += static_cast<std::size_t>(options.batch)) {
      const std::size_t n = std::min(static_cast<std::size_t>(options.batch), train.size() - first);
      const auto [pixels, ego] = probe_inputs(cache, a, normalisation, train, first, n, options.frame_gap);
      std::vector<float> target(n), weight(n);
      for (std::size_t i = 0; i < n; ++i) {
        target[i] = train[first + i].unsafe ? 1.0F : 0.0F;
        weight[i] = train[first + i].unsafe ? unsafe_weight : safe_weight;
      }
      const torch::Tensor loss = torch::binary_cross_entropy_with_logits(net->forward(pixels, ego),
                                                                         torch::tensor(target), torch::tensor(weight));
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
      loss_sum += loss.item<double>();
      ++batches;
      if (observer.on_progress) {
        observer.on_progress(epoch, options.epochs, static_cast<std::int64_t>(first + n),
                             static_cast<std::int64_t>(train.size()), loss_sum / static_cast<double>(batches));
      }
    }
  }

  torch::NoGradGuard no_grad;
  net->eval();
  std::map<std::string, Counts> by_category;
  for (std::size_t first = 0; first < scored_frames.size(); first += 256) {
    const std::size_t n = std::min<std::size_t>(256, scored_frames.size() - first);
    const auto [pixels, ego] = probe_inputs(cache, a, normalisation, scored_frames, first, n, options.frame_gap);
    const torch::Tensor logit = net->forward(pixels, ego);
    for (std::size_t i = 0; i < n; ++i) {
      const ProbeFrame& f = scored_frames[first + i];
      const dataset::ClipMeta& meta = cache.clips()[f.clip].meta;
      const bool flagged = logit[static_cast<std::int64_t>(i)].item<float>() > 0.0F;
      by_category[meta.category + "/" + meta.variant].add(f.unsafe, flagged);
      by_category["all"].add(f.unsafe, flagged);
    }
  }
  nlohmann::json rig = nlohmann::json::array();
  const dataset::ClipMeta& first_clip = cache.clips().front().meta;
  for (std::size_t v = 0; v < first_clip.views.size(); ++v) {
    rig.push_back({{"view", first_clip.views[v]}, {"horizontal_fov_deg", first_clip.horizontal_fov_deg[v]}});
  }
  nlohmann::json categories = nlohmann::json::object();
  for (const auto& [name, counts] : by_category) categories[name] = counts.json();
  return {{"dataset", options.dataset},           {"image_size", a.image_size}, {"rig", rig},
          {"train_frames", train.size()},         {"epochs", options.epochs},   {"frame_gap", options.frame_gap},
          {"scored_split", options.scored_split}, {"against_truth", categories}};
}

}  // namespace lsre::train
