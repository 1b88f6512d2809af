// Stage 1 (see world_model_stage.hpp).
#include "lsre/train/world_model_stage.hpp"

#include <cmath>
#include <stdexcept>

namespace lsre::train {
namespace {

using models::torch_reference::Gaussian;

std::vector<torch::Tensor> all_parameters(std::initializer_list<torch::nn::Module*> modules) {
  std::vector<torch::Tensor> parameters;
  for (torch::nn::Module* module : modules) {
    for (const torch::Tensor& parameter : module->parameters()) parameters.push_back(parameter);
  }
  return parameters;
}

Gaussian detached(const Gaussian& g) { return {g.mean.detach(), g.std.detach()}; }

void check_finite(double value, const char* name, std::int64_t step) {
  if (!std::isfinite(value)) {
    throw TrainingDiverged("stage 1 step " + std::to_string(step) + ": the " + name + " loss is " +
                           (std::isnan(value) ? "NaN" : "infinite") + "; lower the learning rate or check the data");
  }
}

}  // namespace

void use_channels_last(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  for (torch::Tensor& parameter : module.parameters()) {
    if (parameter.dim() == 4) parameter.set_data(parameter.contiguous(torch::MemoryFormat::ChannelsLast));
  }
}

torch::Tensor gaussian_kl(const Gaussian& q, const Gaussian& p) {
  const torch::Tensor variance_ratio = (q.std / p.std).pow(2);
  const torch::Tensor mean_term = ((q.mean - p.mean) / p.std).pow(2);
  return (0.5 * (variance_ratio + mean_term - 1.0) - torch::log(q.std / p.std)).sum(-1);
}

WorldModelStage::WorldModelStage(models::torch_reference::WorldModel& model,
                                 const models::ModelArchitecture& architecture, const WorldModelOptions& options,
                                 double unsafe_share)
    : model_(model),
      architecture_(architecture),
      options_(options),
      decoder_(architecture, options.decoder_side),
      ego_head_(architecture),
      semantic_head_(architecture),
      parameters_(all_parameters(
          {model_->encoder.get(), model_->rssm.get(), decoder_.get(), ego_head_.get(), semantic_head_.get()})),
      optimizer_(parameters_, torch::optim::AdamOptions(options.learning_rate).eps(1e-5)) {
  use_channels_last(*model_->encoder);
  std::vector<float> weights(static_cast<std::size_t>(architecture.view_count()), 1.0F);
  if (!options.view_weights.empty()) {
    if (options.view_weights.size() != weights.size()) {
      throw std::invalid_argument("view weights: " + std::to_string(options.view_weights.size()) +
                                  " given for a model of " + std::to_string(weights.size()) + " views");
    }
    for (std::size_t v = 0; v < weights.size(); ++v) weights[v] = static_cast<float>(options.view_weights[v]);
  }
  view_weights_ = torch::tensor(weights);
  if (options.semantic_weight > 0.0) {
    if (!(unsafe_share > 0.0 && unsafe_share < 1.0)) {
      throw std::invalid_argument(
          "stage 1: the semantic head needs labels of both classes in the training clips (run lsre label)");
    }
    // Each class weighs as much as the other, as in stage 2.
    unsafe_weight_ = 0.5 / unsafe_share;
    safe_weight_ = 0.5 / (1.0 - unsafe_share);
  }
}

std::pair<torch::Tensor, torch::Tensor> WorldModelStage::semantic_loss(const torch::Tensor& feature,
                                                                       const torch::Tensor& unsafe,
                                                                       const torch::Tensor& known) {
  const torch::Tensor weight = known * (unsafe * unsafe_weight_ + (1.0 - unsafe) * safe_weight_);
  const torch::Tensor loss = torch::binary_cross_entropy_with_logits(semantic_head_->forward(feature), unsafe, weight,
                                                                     {}, at::Reduction::Sum);
  return {loss, known.sum()};
}

torch::Tensor WorldModelStage::reconstruction_loss(const torch::Tensor& feature, const torch::Tensor& pixels) {
  const models::ModelArchitecture& a = architecture_;
  const std::int64_t frames = pixels.size(0);
  const std::int64_t views = a.view_count();
  const int side = options_.decoder_side;
  torch::Tensor target = pixels.flatten(0, 1);
  if (side != a.image_size) target = torch::avg_pool2d(target, a.image_size / side);
  target = target.reshape({frames, views, 3, side, side});
  const torch::Tensor per_view = (decoder_->forward(feature) - target).pow(2).sum({2, 3, 4});  // [frames, V]
  return (per_view * view_weights_).sum(1).mean();
}

WorldModelLosses WorldModelStage::forward(const SequenceBatch& batch, std::int64_t phase, torch::Tensor& total) {
  const models::ModelArchitecture& a = architecture_;
  const std::int64_t length = batch.views.size(0);
  const std::int64_t count = batch.views.size(1);
  const std::int64_t frames = length * count;
  const std::int64_t views = a.view_count();
  const torch::Tensor pixels =
      models::torch_reference::normalise_views(batch.views.reshape({frames, views, a.image_size, a.image_size, 3}));
  const torch::Tensor embed =
      model_->encoder->forward(pixels, batch.ego.reshape({frames, a.ego_dim})).reshape({length, count, a.embed});

  torch::Tensor h = torch::zeros({count, a.deter});
  torch::Tensor z = torch::zeros({count, a.stoch});
  std::vector<torch::Tensor> features, deterministic, posterior_means, kl_dynamics, kl_representation, kl_raw;
  for (std::int64_t t = 0; t < length; ++t) {
    h = model_->rssm->transition(h, z, batch.action[t]);
    const Gaussian prior = model_->rssm->prior(h);
    const Gaussian posterior = model_->rssm->posterior(h, embed[t]);
    z = posterior.mean + posterior.std * torch::randn_like(posterior.std);
    features.push_back(torch::cat({h, z}, 1));
    deterministic.push_back(h);
    posterior_means.push_back(posterior.mean);
    const torch::Tensor kl = gaussian_kl(posterior, prior);
    kl_raw.push_back(kl.detach());
    kl_dynamics.push_back(gaussian_kl(detached(posterior), prior).clamp_min(options_.free_nats));
    kl_representation.push_back(gaussian_kl(posterior, detached(prior)).clamp_min(options_.free_nats));
  }
  const torch::Tensor feature = torch::stack(features);  // [T, B, deter + stoch]

  const torch::Tensor reconstruction = reconstruction_loss(feature.reshape({frames, -1}), pixels);
  const torch::Tensor next_ego = batch.ego.slice(0, 1);
  const torch::Tensor ego = (ego_head_->forward(feature.slice(0, 0, length - 1)) - next_ego).pow(2).sum(-1).mean();
  const torch::Tensor kl = options_.kl_dynamics * torch::stack(kl_dynamics).mean() +
                           options_.kl_representation * torch::stack(kl_representation).mean();
  total = reconstruction + options_.ego_weight * ego + kl;
  WorldModelLosses losses;
  if (options_.semantic_weight > 0.0) {
    const auto [posterior_sum, posterior_count] =
        semantic_loss(feature, batch.unsafe.slice(0, 0, length), batch.known.slice(0, 0, length));
    const torch::Tensor semantic = posterior_sum / posterior_count.clamp_min(1.0);
    // Open loop from the posterior means (as Monitor's rollout starts) of
    // one frame in `overshoot_stride`, a different phase each step, with the
    // actions the ego then took: step k predicts frame t + k, past the
    // sequence's end too (the batch carries those frames' actions and labels).
    const std::int64_t stride = options_.overshoot_stride;
    const torch::Tensor starts = torch::arange(phase % stride, length, stride, torch::kLong);
    torch::Tensor over_sum = torch::zeros({});
    torch::Tensor over_count = torch::zeros({});
    torch::Tensor h_ahead = torch::stack(deterministic).index_select(0, starts);
    torch::Tensor z_ahead = torch::stack(posterior_means).index_select(0, starts);
    const std::int64_t carried = batch.action.size(0);
    for (std::int64_t k = 1; k <= options_.overshoot; ++k) {
      const torch::Tensor reached = starts.masked_select(starts + k < carried) + k;
      const std::int64_t n = reached.size(0);
      if (n == 0) break;
      h_ahead = model_->rssm
                    ->transition(h_ahead.slice(0, 0, n).flatten(0, 1), z_ahead.slice(0, 0, n).flatten(0, 1),
                                 batch.action.index_select(0, reached).flatten(0, 1))
                    .reshape({n, count, a.deter});
      z_ahead = model_->rssm->prior(h_ahead.flatten(0, 1)).mean.reshape({n, count, a.stoch});
      const auto [sum, known] = semantic_loss(torch::cat({h_ahead, z_ahead}, -1), batch.unsafe.index_select(0, reached),
                                              batch.known.index_select(0, reached));
      over_sum = over_sum + sum;
      over_count = over_count + known;
    }
    const torch::Tensor overshoot = over_sum / over_count.clamp_min(1.0);
    total = total + options_.semantic_weight * (semantic + overshoot);
    losses.semantic = semantic.item<double>();
    losses.overshoot = overshoot.item<double>();
  }
  losses.total = total.item<double>();
  losses.reconstruction = reconstruction.item<double>();
  losses.ego = ego.item<double>();
  losses.kl = torch::stack(kl_raw).mean().item<double>();
  return losses;
}

WorldModelLosses WorldModelStage::train_step(const SequenceBatch& batch, std::int64_t step) {
  torch::Tensor total;
  const WorldModelLosses losses = forward(batch, step, total);
  check_finite(losses.reconstruction, "reconstruction", step);
  check_finite(losses.ego, "ego-state", step);
  check_finite(losses.kl, "KL", step);
  check_finite(losses.semantic, "semantic", step);
  check_finite(losses.overshoot, "overshooting", step);
  check_finite(losses.total, "total", step);
  optimizer_.zero_grad();
  total.backward();
  const double norm = torch::nn::utils::clip_grad_norm_(parameters_, options_.gradient_clip);
  check_finite(norm, "gradient norm of the", step);
  optimizer_.step();
  return losses;
}

void WorldModelStage::save(torch::serialize::OutputArchive& archive) {
  torch::serialize::OutputArchive model, decoder, ego_head, semantic_head, optimizer;
  model_->save(model);
  decoder_->save(decoder);
  ego_head_->save(ego_head);
  semantic_head_->save(semantic_head);
  optimizer_.save(optimizer);
  archive.write("model", model);
  archive.write("decoder", decoder);
  archive.write("ego_head", ego_head);
  archive.write("semantic_head", semantic_head);
  archive.write("optimizer", optimizer);
}

void WorldModelStage::load(torch::serialize::InputArchive& archive) {
  torch::serialize::InputArchive model, decoder, ego_head, semantic_head, optimizer;
  archive.read("model", model);
  archive.read("decoder", decoder);
  archive.read("ego_head", ego_head);
  archive.read("semantic_head", semantic_head);
  archive.read("optimizer", optimizer);
  model_->load(model);
  decoder_->load(decoder);
  ego_head_->load(ego_head);
  semantic_head_->load(semantic_head);
  use_channels_last(*model_->encoder);
  optimizer_.load(optimizer);
}

}  // namespace lsre::train
