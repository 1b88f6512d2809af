// Monitor (see monitor.hpp).
#include "lsre/models/monitor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::models {
namespace {

bool all_finite(std::span<const float> values) noexcept {
  return std::all_of(values.begin(), values.end(), [](float value) { return std::isfinite(value); });
}

int batch_for(const std::vector<ActionPlan>& plans) {
  if (plans.size() > kMaxCounterfactualPlans) {
    throw std::invalid_argument("Monitor: " + std::to_string(plans.size()) + " counterfactual plans, at most " +
                                std::to_string(kMaxCounterfactualPlans));
  }
  return 1 + static_cast<int>(plans.size());
}

}  // namespace

Monitor::Monitor(const Model& model, MonitorConfig config)
    : metadata_(model.metadata),
      plans_(std::move(config.counterfactual_plans)),
      state_hysteresis_(model.metadata.state_band.theta_low, model.metadata.state_band.theta_high),
      warning_hysteresis_(model.metadata.warning_band.theta_low, model.metadata.warning_band.theta_high) {
  const ModelArchitecture& a = metadata_.architecture;
  const int batch = batch_for(plans_);
  check_counterfactual_plans(plans_, a.action_dim);
  if (model.metadata.state_window < 1 || model.metadata.state_window > kMaxStateWindow) {
    throw std::invalid_argument("Monitor: a state window of " + std::to_string(model.metadata.state_window) +
                                " ticks; it must be 1.." + std::to_string(kMaxStateWindow));
  }
  h_ = AlignedBuffer(static_cast<std::size_t>(a.deter));
  h_next_ = AlignedBuffer(h_.size());
  z_ = AlignedBuffer(static_cast<std::size_t>(a.stoch));
  ego_ = AlignedBuffer(static_cast<std::size_t>(a.ego_dim));
  action_ = AlignedBuffer(static_cast<std::size_t>(a.action_dim));
  embed_ = AlignedBuffer(static_cast<std::size_t>(a.embed));
  if (!config.camera_sizes.empty()) {
    if (config.camera_sizes.size() != static_cast<std::size_t>(a.view_count())) {
      throw std::invalid_argument("Monitor: " + std::to_string(config.camera_sizes.size()) +
                                  " camera sizes for a model with " + std::to_string(a.view_count()) + " views");
    }
    for (const CameraSize& size : config.camera_sizes) resizers_.emplace_back(size.width, size.height, a.image_size);
  }
  model_views_.resize(static_cast<std::size_t>(a.view_count()));
  accelerator_ = std::move(config.accelerator);
  if (accelerator_) {
    if (accelerator_->batch() != batch || accelerator_->horizon() != model.metadata.horizon) {
      throw std::invalid_argument("Monitor: the accelerator was built for batch " +
                                  std::to_string(accelerator_->batch()) + " and horizon " +
                                  std::to_string(accelerator_->horizon()) + ", the Monitor needs " +
                                  std::to_string(batch) + " and " + std::to_string(model.metadata.horizon));
    }
    rollout_actions_ = AlignedBuffer(static_cast<std::size_t>(model.metadata.horizon) * static_cast<std::size_t>(batch) *
                                     static_cast<std::size_t>(a.action_dim));
  } else {
    engine_ = std::make_unique<CpuEngine>(model, batch);
    rollout_ = std::make_unique<Rollout>(*engine_, plans_);
  }
  reset();
}

std::string_view Monitor::engine_name() const noexcept { return accelerator_ ? accelerator_->name() : "cpu"; }

void Monitor::clear_latent_state() noexcept {
  h_.fill(0.0F);
  z_.fill(0.0F);
}

void Monitor::reset() noexcept {
  clear_latent_state();
  if (accelerator_) accelerator_->reset();
  state_hysteresis_.reset();
  warning_hysteresis_.reset();
  recent_count_ = 0;
  recent_next_ = 0;
  sequence_ = 0;
}

RiskReport Monitor::fault(std::uint32_t faults, std::int64_t started_ns) noexcept {
  RiskReport report;  // state FAULT, unsafe, risk 1 by default
  report.sequence = sequence_++;
  report.faults = faults;
  report.timings.total_ns = rt::monotonic_now_ns() - started_ns;
  return report;
}

RiskReport Monitor::step(const Observation& observation) noexcept {
  const std::int64_t started = rt::monotonic_now_ns();
  const ModelArchitecture& a = metadata_.architecture;
  const ModelMetadata& metadata = metadata_;

  if (observation.views.size() != static_cast<std::size_t>(a.view_count()) ||
      std::any_of(observation.views.begin(), observation.views.end(),
                  [](const auto* view) { return view == nullptr; })) {
    return fault(kFaultMissingView, started);
  }
  if (observation.ego.size() != ego_.size() || observation.action.size() != action_.size() ||
      !all_finite(observation.ego) || !all_finite(observation.action)) {
    return fault(kFaultInputNotFinite, started);
  }
  // A bad plan is the planner's fault, not the model's: refuse it before it
  // reaches the latent state.
  if (!observation.planned_actions.empty() &&
      (observation.planned_actions.size() != static_cast<std::size_t>(metadata.horizon) * action_.size() ||
       !all_finite(observation.planned_actions))) {
    return fault(kFaultPlanInvalid, started);
  }

  RiskReport report;
  report.sequence = sequence_++;
  metadata_.normalisation.normalise_ego(observation.ego.data(), ego_.data());
  metadata_.normalisation.normalise_action(observation.action.data(), action_.data());
  std::span<const std::uint8_t* const> views = observation.views;
  if (!resizers_.empty()) {
    for (std::size_t view = 0; view < resizers_.size(); ++view) {
      ViewResizer& resizer = resizers_[view];
      model_views_[view] =
          resizer.resize(observation.views[view], static_cast<std::size_t>(resizer.source_width()) * 3);
    }
    views = model_views_;
  }
  if (!run_model(observation, views, report, started)) {
    clear_latent_state();  // a NaN in h or z would poison every later step
    if (accelerator_) accelerator_->reset();
    report.faults |= kFaultModelNotFinite;
    report.state = RiskState::fault;
    report.unsafe = true;
    report.warning = true;
    report.risk = 1.0F;
    recent_count_ = 0;  // margins of the poisoned state are not averaged into the next
    recent_next_ = 0;
    return report;
  }
  classify(report);
  return report;
}

bool Monitor::run_model(const Observation& observation, std::span<const std::uint8_t* const> views, RiskReport& report,
                        std::int64_t started) noexcept {
  if (accelerator_) return run_accelerated(observation, views, report, started);
  CpuEngine& engine = *engine_;
  engine.encode(views, ego_.data(), embed_.data());
  const std::int64_t encoded = rt::monotonic_now_ns();

  engine.transition(h_.data(), z_.data(), action_.data(), h_next_.data(), 1);
  h_.swap(h_next_);
  engine.posterior(h_.data(), embed_.data(), z_.data(), nullptr);
  engine.state_margin(h_.data(), z_.data(), &report.margin);
  // V_t's first term is the rollout classifier's margin now, which is the
  // state's own only when the model has one classifier.
  float rollout_margin = report.margin;
  if (metadata_.architecture.state_classifier) engine.margin(h_.data(), z_.data(), &rollout_margin, 1);
  const std::int64_t filtered = rt::monotonic_now_ns();

  const RolloutResult rollout =
      rollout_->run(h_.data(), z_.data(), rollout_margin, observation.action.data(), observation.planned_actions,
                    metadata_.horizon, observation.rollout_deadline_ns);
  const std::int64_t rolled_out = rt::monotonic_now_ns();
  report.value = rollout.value;
  report.steps = rollout.steps;
  report.rollout_cut_short = rollout.cut_short;
  report.counterfactual_count = static_cast<std::uint32_t>(rollout.counterfactual_values.size());
  std::copy(rollout.counterfactual_values.begin(), rollout.counterfactual_values.end(),
            report.counterfactual_values.begin());
  report.timings = {encoded - started, filtered - encoded, rolled_out - filtered, rolled_out - started};
  return std::isfinite(report.margin) && std::isfinite(report.value) && all_finite(h_.span()) &&
         all_finite(z_.span()) && all_finite(rollout.counterfactual_values);
}

bool Monitor::run_accelerated(const Observation& observation, std::span<const std::uint8_t* const> views,
                              RiskReport& report, std::int64_t started) noexcept {
  const int horizon = metadata_.horizon;
  fill_rollout_actions(metadata_.normalisation, plans_, observation.action.data(), observation.planned_actions, horizon,
                       rollout_actions_.data());
  const AcceleratedStepInput in{views, ego_.data(), action_.data(), rollout_actions_.data()};
  AcceleratedStepOutput out;
  const bool ran = accelerator_->step(in, out);
  const std::int64_t finished = rt::monotonic_now_ns();
  report.margin = out.margin;
  report.value = out.value;
  report.steps = horizon;
  report.counterfactual_count = static_cast<std::uint32_t>(plans_.size());
  std::copy(out.counterfactual_values.begin(), out.counterfactual_values.begin() + report.counterfactual_count,
            report.counterfactual_values.begin());
  report.timings = {0, 0, 0, finished - started};  // one graph: the stages are not timed apart on the host
  const std::span<const float> counterfactual(report.counterfactual_values.data(), report.counterfactual_count);
  return ran && out.state_finite && std::isfinite(report.margin) && std::isfinite(report.value) &&
         all_finite(counterfactual);
}

void Monitor::classify(RiskReport& report) noexcept {
  const ModelMetadata& metadata = metadata_;
  const auto window = static_cast<std::size_t>(metadata.state_window);
  recent_margins_[recent_next_] = report.margin;
  recent_next_ = (recent_next_ + 1) % window;
  recent_count_ = std::min(recent_count_ + 1, window);
  float sum = 0.0F;
  for (std::size_t i = 0; i < recent_count_; ++i) sum += recent_margins_[i];
  report.state_signal = sum / static_cast<float>(recent_count_);
  report.unsafe = state_hysteresis_.update(report.state_signal);
  report.warning = warning_hysteresis_.update(report.value);
  report.risk = std::clamp((metadata.margin - report.state_signal) / (2.0F * metadata.margin), 0.0F, 1.0F);
  if (report.unsafe) {
    report.state = RiskState::unsafe;
  } else if (report.warning || report.state_signal < state_hysteresis_.theta_high()) {
    report.state = RiskState::caution;  // safe now, but warned of what is ahead, or inside the band on the way down
  } else {
    report.state = RiskState::safe;
  }
}

}  // namespace lsre::models
