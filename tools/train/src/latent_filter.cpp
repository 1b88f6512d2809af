// Whole-clip filtering and rollouts (see latent_filter.hpp).
#include "lsre/train/latent_filter.hpp"

#include "lsre/train/sequence_loader.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace lsre::train {
namespace {

constexpr int kEncodeChunk = 128;  // frames encoded at once

}  // namespace

ClipLatents filter_clip(models::torch_reference::WorldModel& world_model, const models::ModelArchitecture& a,
                        const FrameCache& cache, const CachedClip& clip, const models::Normalisation& normalisation) {
  torch::NoGradGuard no_grad;
  const int frames = clip.meta.frames;
  torch::Tensor ego = torch::empty({frames, a.ego_dim});
  torch::Tensor action = torch::empty({frames, a.action_dim});
  normalised_ego_and_action(clip, 0, frames, normalisation, ego.data_ptr<float>(), action.data_ptr<float>());
  std::vector<torch::Tensor> embeds;
  for (int first = 0; first < frames; first += kEncodeChunk) {
    const int count = std::min(kEncodeChunk, frames - first);
    const torch::Tensor bytes = torch::from_blob(const_cast<std::uint8_t*>(cache.frame(clip.first_frame + first)),
                                                 {count, a.view_count(), a.image_size, a.image_size, 3}, torch::kUInt8);
    embeds.push_back(world_model->encoder->forward(models::torch_reference::normalise_views(bytes),
                                                   ego.slice(0, first, first + count)));
  }
  const torch::Tensor embed = torch::cat(embeds);
  torch::Tensor h = torch::zeros({1, a.deter});
  torch::Tensor z = torch::zeros({1, a.stoch});
  std::vector<torch::Tensor> features;
  for (int t = 0; t < frames; ++t) {
    h = world_model->rssm->transition(h, z, action.slice(0, t, t + 1));
    z = world_model->rssm->posterior(h, embed.slice(0, t, t + 1)).mean;
    features.push_back(torch::cat({h, z}, 1));
  }
  return {torch::cat(features), action};
}

torch::Tensor clip_margins(models::torch_reference::WorldModel& world_model, const ClipLatents& latents) {
  torch::NoGradGuard no_grad;
  return world_model->risk_state_classifier()->forward(latents.feature);
}

std::vector<torch::Tensor> rollout_features(models::torch_reference::WorldModel& world_model,
                                            const models::ModelArchitecture& a, const ClipLatents& latents,
                                            const std::vector<int>& steps) {
  torch::NoGradGuard no_grad;
  const std::int64_t frames = latents.feature.size(0);
  torch::Tensor h = latents.feature.slice(1, 0, a.deter);
  torch::Tensor z = latents.feature.slice(1, a.deter);
  std::vector<torch::Tensor> reached;
  int k = 0;
  for (const int wanted : steps) {
    for (; k < wanted; ++k) {
      h = world_model->rssm->transition(h, z, latents.action);
      z = world_model->rssm->prior(h).mean;
    }
    reached.push_back(torch::cat({h, z}, 1).slice(0, 0, std::max<std::int64_t>(0, frames - wanted)));
  }
  return reached;
}

torch::Tensor clip_rollout_margins(models::torch_reference::WorldModel& world_model,
                                   const models::ModelArchitecture& a, const ClipLatents& latents, int horizon) {
  torch::NoGradGuard no_grad;
  torch::Tensor h = latents.feature.slice(1, 0, a.deter);
  torch::Tensor z = latents.feature.slice(1, a.deter);
  std::vector<torch::Tensor> margins = {world_model->classifier->forward(latents.feature)};
  for (int k = 0; k < horizon; ++k) {
    h = world_model->rssm->transition(h, z, latents.action);
    z = world_model->rssm->prior(h).mean;
    margins.push_back(world_model->classifier->forward(torch::cat({h, z}, 1)));
  }
  return torch::stack(margins, 1);
}

torch::Tensor rollout_values(const torch::Tensor& margins, int horizon, float gamma) {
  if (horizon < 0 || horizon >= margins.size(1)) {
    throw std::invalid_argument("rollout_values: horizon " + std::to_string(horizon) + " needs " +
                                std::to_string(horizon + 1) + " margin columns, the rollout has " +
                                std::to_string(margins.size(1)) + " (roll out at least as far)");
  }
  torch::NoGradGuard no_grad;
  // Weights gamma^k for k = 0..K, normalised by their sum, as Rollout::run weighs the margins.
  std::vector<float> weights;
  double discount = 1.0;
  double discount_sum = 0.0;
  for (int k = 0; k <= horizon; ++k) {
    weights.push_back(static_cast<float>(discount));
    discount_sum += discount;
    discount *= gamma;
  }
  const torch::Tensor weight = torch::tensor(weights) / static_cast<float>(discount_sum);
  return (margins.slice(1, 0, horizon + 1) * weight).sum(1);
}

}  // namespace lsre::train
