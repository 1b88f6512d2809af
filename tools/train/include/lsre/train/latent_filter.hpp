// The trained world model run over whole clips exactly as Monitor::step runs
// it on the vehicle: from a zero state, h_t = GRU(h_{t-1}, z_{t-1}, a_t),
// z_t = the posterior mean; then the margin g_t and the rollout value V_t
// (K prior-mean steps with a_t held, discounted mean of g). Stage 2 trains
// on these features and calibration chooses thresholds on these signals, so
// both see what the daemon will see, not the training windows.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "lsre/models/model_metadata.hpp"
#include "lsre/models/torch/world_model.hpp"
#include "lsre/train/frame_cache.hpp"

namespace lsre::train {

struct ClipLatents {
  torch::Tensor feature;  ///< [frames, deter + stoch] = [h_t, z_t]
  torch::Tensor action;   ///< [frames, action_dim], normalised a_t
};

/// No gradients; `world_model` in its trained state.
ClipLatents filter_clip(models::torch_reference::WorldModel& world_model, const models::ModelArchitecture& architecture,
                        const FrameCache& cache, const CachedClip& clip, const models::Normalisation& normalisation);

/// The risk state's g_t of every frame (the state classifier's where the model has one): [frames].
torch::Tensor clip_margins(models::torch_reference::WorldModel& world_model, const ClipLatents& latents);

/// The features V_t's rollout reaches: for each of `steps` (ascending, each
/// k >= 1), the prior-mean feature k steps ahead of every frame t < frames - k,
/// a_t held, as [frames - k, deter + stoch], in the order of `steps`.
std::vector<torch::Tensor> rollout_features(models::torch_reference::WorldModel& world_model,
                                            const models::ModelArchitecture& architecture, const ClipLatents& latents,
                                            const std::vector<int>& steps);

/// The rollout classifier's g along every frame's rollout, a_t held:
/// [frames, horizon + 1], column k the margin k steps ahead (column 0: now).
torch::Tensor clip_rollout_margins(models::torch_reference::WorldModel& world_model,
                                   const models::ModelArchitecture& architecture, const ClipLatents& latents,
                                   int horizon);

/// V_t of every frame (docs/architecture.md section 4) from clip_rollout_margins'
/// columns 0..horizon, discounted by gamma: [frames]. Throws
/// std::invalid_argument when the margins reach fewer than `horizon` steps.
torch::Tensor rollout_values(const torch::Tensor& margins, int horizon, float gamma);

}  // namespace lsre::train
