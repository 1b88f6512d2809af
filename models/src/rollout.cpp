// Rollout (see rollout.hpp).
#include "lsre/models/rollout.hpp"

#include <cmath>
#include <stdexcept>

#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::models {
namespace {
constexpr int kMaxActionDim = 16;  // room for one raw action on the stack
}  // namespace

std::vector<ActionPlan> default_counterfactual_plans() {
  const float hold = std::nanf("");
  return {{"brake gently", {-2.0F, hold}}, {"brake hard", {-5.0F, hold}}, {"keep right", {hold, -0.05F}}};
}

void check_counterfactual_plans(const std::vector<ActionPlan>& plans, int action_dim) {
  if (action_dim > kMaxActionDim) {
    throw std::invalid_argument("Rollout: action_dim " + std::to_string(action_dim) + " exceeds " +
                                std::to_string(kMaxActionDim));
  }
  for (const ActionPlan& plan : plans) {
    if (plan.action.size() != static_cast<std::size_t>(action_dim)) {
      throw std::invalid_argument("Rollout: plan '" + plan.name + "' has " + std::to_string(plan.action.size()) +
                                  " action values, the model takes " + std::to_string(action_dim));
    }
  }
}

Rollout::Rollout(CpuEngine& engine, std::vector<ActionPlan> plans)
    : engine_(engine), plans_(std::move(plans)), batch_(1 + static_cast<int>(plans_.size())) {
  const ModelArchitecture& a = engine_.architecture();
  if (batch_ > engine_.max_batch()) {
    throw std::invalid_argument("Rollout: " + std::to_string(plans_.size()) +
                                " counterfactual plans need an engine batch of " + std::to_string(batch_) +
                                ", the engine has " + std::to_string(engine_.max_batch()));
  }
  check_counterfactual_plans(plans_, a.action_dim);
  const auto batch = static_cast<std::size_t>(batch_);
  h_ = AlignedBuffer(batch * a.deter);
  h_next_ = AlignedBuffer(batch * a.deter);
  z_ = AlignedBuffer(batch * a.stoch);
  actions_ = AlignedBuffer(batch * a.action_dim);
  margins_ = AlignedBuffer(batch);
  weighted_sums_ = AlignedBuffer(batch);
  values_ = AlignedBuffer(batch);
}

void fill_rollout_actions(const Normalisation& normalisation, const std::vector<ActionPlan>& plans,
                          const float* action_raw, std::span<const float> planned_actions, int horizon,
                          float* out) noexcept {
  const auto action_dim = static_cast<int>(normalisation.action_mean.size());
  const auto batch = 1 + static_cast<int>(plans.size());
  const bool follow_plan = planned_actions.size() >= static_cast<std::size_t>(horizon) * action_dim;
  float raw[kMaxActionDim];
  for (int step = 0; step < horizon; ++step) {
    float* columns = out + static_cast<std::ptrdiff_t>(step) * batch * action_dim;
    const float* own = follow_plan ? planned_actions.data() + static_cast<std::size_t>(step) * action_dim : action_raw;
    normalisation.normalise_action(own, columns);
    for (int plan = 0; plan < batch - 1; ++plan) {
      for (int i = 0; i < action_dim; ++i) {
        const float value = plans[plan].action[i];
        raw[i] = std::isnan(value) ? action_raw[i] : value;
      }
      normalisation.normalise_action(raw, columns + (plan + 1) * action_dim);
    }
  }
}

RolloutResult Rollout::run(const float* h, const float* z, float margin_now, const float* action_raw,
                           std::span<const float> planned_actions, int horizon, std::int64_t deadline_ns) noexcept {
  const ModelArchitecture& a = engine_.architecture();
  const int deter = a.deter;
  const int stoch = a.stoch;
  const int action_dim = a.action_dim;
  const float gamma = engine_.metadata().gamma;
  const bool follow_plan = planned_actions.size() >= static_cast<std::size_t>(horizon) * action_dim;

  // Every column starts from the same posterior state.
  for (int column = 0; column < batch_; ++column) {
    std::copy(h, h + deter, h_.data() + column * deter);
    std::copy(z, z + stoch, z_.data() + column * stoch);
    weighted_sums_[column] = margin_now;
  }
  // Counterfactual actions are constant: normalise them once.
  AlignedBuffer& actions = actions_;
  for (int plan = 0; plan < batch_ - 1; ++plan) {
    float raw[kMaxActionDim];
    for (int i = 0; i < action_dim; ++i) {
      const float value = plans_[plan].action[i];
      raw[i] = std::isnan(value) ? action_raw[i] : value;
    }
    engine_.normalise_action(raw, actions.data() + (plan + 1) * action_dim);
  }

  float discount = 1.0F;
  float discount_sum = 1.0F;
  int steps = 0;
  bool cut_short = false;
  for (; steps < horizon; ++steps) {
    if (deadline_ns != 0 && rt::monotonic_now_ns() >= deadline_ns) {
      cut_short = true;
      break;
    }
    const float* own = follow_plan ? planned_actions.data() + static_cast<std::size_t>(steps) * action_dim : action_raw;
    engine_.normalise_action(own, actions.data());
    engine_.transition(h_.data(), z_.data(), actions.data(), h_next_.data(), batch_);
    h_.swap(h_next_);
    engine_.prior(h_.data(), z_.data(), nullptr, batch_);
    engine_.margin(h_.data(), z_.data(), margins_.data(), batch_);
    discount *= gamma;
    discount_sum += discount;
    for (int column = 0; column < batch_; ++column) weighted_sums_[column] += discount * margins_[column];
  }
  for (int column = 0; column < batch_; ++column) values_[column] = weighted_sums_[column] / discount_sum;
  return {steps, cut_short, values_[0], std::span<const float>(values_.data() + 1, values_.size() - 1)};
}

}  // namespace lsre::models
