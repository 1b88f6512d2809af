// Hysteresis, Rollout and Monitor on random models: band transitions, the
// value formula, counterfactual batches equal to separate rollouts, anytime
// cut-off, determinism, zero allocations per step, and FAULT (never SAFE) on
// broken inputs or a model that produces NaN; and on a model whose margins are
// known by hand, every output of a step against its hand-computed value.
#include "lsre/models/monitor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "allocation_counter.hpp"
#include "known_value_model.hpp"
#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::models {
namespace {

Model test_model(std::uint64_t seed = 3) {
  return random_model(ModelMetadata::with_identity_normalisation(ModelArchitecture{}), seed);
}

/// Four random views and an ego state / action, kept alive for an Observation.
struct ObservationData {
  explicit ObservationData(const ModelArchitecture& a, std::uint64_t seed) {
    std::mt19937 random(static_cast<std::uint32_t>(seed));
    std::uniform_int_distribution<int> pixel(0, 255);
    std::normal_distribution<float> normal(0.0F, 1.0F);
    for (int view = 0; view < a.view_count(); ++view) {
      images.emplace_back(static_cast<std::size_t>(a.image_size * a.image_size * 3));
      for (auto& value : images.back()) value = static_cast<std::uint8_t>(pixel(random));
    }
    for (auto& image : images) pointers.push_back(image.data());
    for (int i = 0; i < a.ego_dim; ++i) ego.push_back(normal(random));
    for (int i = 0; i < a.action_dim; ++i) action.push_back(normal(random));
  }
  [[nodiscard]] Observation observation() const { return {pointers, ego, action, {}, 0}; }

  std::vector<std::vector<std::uint8_t>> images;
  std::vector<const std::uint8_t*> pointers;
  std::vector<float> ego, action;
};

TEST(Hysteresis, ChangesStateOnlyOutsideTheBand) {
  Hysteresis hysteresis(-0.5F, 0.5F);
  EXPECT_FALSE(hysteresis.update(0.0F));
  EXPECT_FALSE(hysteresis.update(-0.49F)) << "inside the band: unchanged";
  EXPECT_TRUE(hysteresis.update(-0.5F)) << "at theta_low: unsafe";
  EXPECT_TRUE(hysteresis.update(0.49F)) << "inside the band: stays unsafe";
  EXPECT_TRUE(hysteresis.update(std::nanf(""))) << "NaN: unchanged";
  EXPECT_FALSE(hysteresis.update(0.5F)) << "at theta_high: safe again";
  EXPECT_FALSE(hysteresis.update(-0.2F));
  EXPECT_TRUE(hysteresis.update(-3.0F));
  hysteresis.reset();
  EXPECT_FALSE(hysteresis.unsafe());
}

TEST(Rollout, ValueIsTheDiscountedMeanOfTheMargins) {
  Model model = test_model();
  model.metadata.gamma = 0.8F;
  CpuEngine engine(model, 1);
  Rollout rollout(engine, {});
  const ModelArchitecture& a = engine.architecture();
  std::mt19937 random(1);
  std::normal_distribution<float> normal;
  std::vector<float> h(static_cast<std::size_t>(a.deter)), z(static_cast<std::size_t>(a.stoch)), action{0.3F, -0.1F};
  for (float& value : h) value = normal(random);
  for (float& value : z) value = normal(random);
  const float margin_now = 0.7F;

  const RolloutResult result = rollout.run(h.data(), z.data(), margin_now, action.data(), {}, 3, 0);
  ASSERT_EQ(result.steps, 3);
  EXPECT_FALSE(result.cut_short);

  // The same three steps by hand with the engine's stages.
  std::vector<float> normalised(2), h_next(h.size());
  engine.normalise_action(action.data(), normalised.data());
  float sum = margin_now;
  float weights = 1.0F;
  float discount = 1.0F;
  for (int step = 0; step < 3; ++step) {
    engine.transition(h.data(), z.data(), normalised.data(), h_next.data(), 1);
    h = h_next;
    engine.prior(h.data(), z.data(), nullptr, 1);
    float g = 0.0F;
    engine.margin(h.data(), z.data(), &g, 1);
    discount *= 0.8F;
    sum += discount * g;
    weights += discount;
  }
  EXPECT_NEAR(result.value, sum / weights, 1e-6F);
}

TEST(Rollout, ACounterfactualBatchEqualsSeparateRollouts) {
  const Model model = test_model();
  const std::vector<ActionPlan> plans = default_counterfactual_plans();
  CpuEngine batched_engine(model, 1 + static_cast<int>(plans.size()));
  Rollout batched(batched_engine, plans);
  CpuEngine single_engine(model, 1);
  Rollout single(single_engine, {});
  const ModelArchitecture& a = model.metadata.architecture;
  std::vector<float> h(static_cast<std::size_t>(a.deter), 0.1F), z(static_cast<std::size_t>(a.stoch), -0.2F);
  const std::vector<float> action{0.5F, 0.02F};

  const RolloutResult together = batched.run(h.data(), z.data(), 0.0F, action.data(), {}, 50, 0);
  ASSERT_EQ(together.counterfactual_values.size(), plans.size());
  EXPECT_NEAR(together.value, single.run(h.data(), z.data(), 0.0F, action.data(), {}, 50, 0).value, 1e-5F);
  for (std::size_t plan = 0; plan < plans.size(); ++plan) {
    std::vector<float> held = action;
    for (std::size_t i = 0; i < held.size(); ++i) {
      if (!std::isnan(plans[plan].action[i])) held[i] = plans[plan].action[i];
    }
    const float separate = single.run(h.data(), z.data(), 0.0F, held.data(), {}, 50, 0).value;
    EXPECT_NEAR(together.counterfactual_values[plan], separate, 1e-5F) << plans[plan].name;
  }
}

/// A random model's engine and a rollout without counterfactual plans, from a fixed state.
class SingleRollout : public ::testing::Test {
 protected:
  SingleRollout()
      : model(test_model()),
        engine(model, 1),
        rollout(engine, {}),
        h(static_cast<std::size_t>(model.metadata.architecture.deter), 0.1F),
        z(static_cast<std::size_t>(model.metadata.architecture.stoch), 0.0F) {}

  Model model;
  CpuEngine engine;
  Rollout rollout;
  std::vector<float> h, z;
};

TEST_F(SingleRollout, ASuppliedPlanIsFollowedStepByStep) {
  const std::vector<float> held{1.0F, 0.0F};
  const std::vector<float> same_as_held(20 * 2, 0.0F);
  std::vector<float> plan = same_as_held;
  for (int step = 0; step < 20; ++step) plan[step * 2] = 1.0F;
  const float value_held = rollout.run(h.data(), z.data(), 0.0F, held.data(), {}, 20, 0).value;
  EXPECT_NEAR(rollout.run(h.data(), z.data(), 0.0F, held.data(), plan, 20, 0).value, value_held, 1e-6F);
  for (int step = 10; step < 20; ++step) plan[step * 2] = -4.0F;  // brake halfway
  EXPECT_NE(rollout.run(h.data(), z.data(), 0.0F, held.data(), plan, 20, 0).value, value_held);
}

TEST_F(SingleRollout, AnytimeModeStopsAtTheDeadline) {
  const std::vector<float> action{0.0F, 0.0F};

  const std::int64_t full_start = rt::monotonic_now_ns();
  const RolloutResult full = rollout.run(h.data(), z.data(), 0.0F, action.data(), {}, 400, 0);
  const std::int64_t per_step = (rt::monotonic_now_ns() - full_start) / 400;
  EXPECT_EQ(full.steps, 400);

  const std::int64_t start = rt::monotonic_now_ns();
  const std::int64_t deadline = start + 40 * per_step;
  const RolloutResult cut = rollout.run(h.data(), z.data(), 0.0F, action.data(), {}, 400, deadline);
  const std::int64_t finished = rt::monotonic_now_ns();
  EXPECT_TRUE(cut.cut_short);
  EXPECT_LT(cut.steps, 400);
  EXPECT_GT(cut.steps, 0);
  // It stops only once the deadline has passed. How late after it depends on
  // preemption (one step on an idle core), so that is measured by
  // `lsre bench`, not asserted here.
  EXPECT_GE(finished, deadline);
  EXPECT_TRUE(std::isfinite(cut.value));
}

TEST(Monitor, StepsAllocateNothing) {
  const Model model = test_model();
  Monitor monitor(model);
  const ObservationData data(model.metadata.architecture, 9);
  test::AllocationCounter counter;  // from the first step on: nothing is set up lazily in a step
  for (int i = 0; i < 1000; ++i) {
    const RiskReport report = monitor.step(data.observation());
    ASSERT_NE(report.state, RiskState::fault);
  }
  EXPECT_EQ(counter.allocations(), 0U);
}

TEST(Monitor, TheSameInputsGiveBitIdenticalReports) {
  const Model model = test_model();
  Monitor first(model);
  Monitor second(model);
  for (std::uint64_t i = 0; i < 20; ++i) {
    const ObservationData data(model.metadata.architecture, i);
    const RiskReport a = first.step(data.observation());
    const RiskReport b = second.step(data.observation());
    EXPECT_EQ(a.sequence, b.sequence);
    EXPECT_EQ(std::memcmp(&a.margin, &b.margin, sizeof(float)), 0);
    EXPECT_EQ(std::memcmp(&a.value, &b.value, sizeof(float)), 0);
    EXPECT_EQ(a.state, b.state);
    EXPECT_EQ(a.steps, 50);
    EXPECT_EQ(std::memcmp(a.counterfactual_values.data(), b.counterfactual_values.data(),
                          sizeof(float) * a.counterfactual_count),
              0);
  }
  first.reset();
  second.reset();
  const ObservationData data(model.metadata.architecture, 0);
  EXPECT_EQ(first.step(data.observation()).sequence, 0U) << "reset restarts the sequence";
}

TEST(Monitor, TheStateAveragesTheMarginAndTheRiskIsItsScaledDistance) {
  Model model = test_model();
  model.metadata.state_window = 3;
  model.metadata.margin = 0.5F;
  Monitor monitor(model);
  std::vector<float> margins;
  for (int seed = 0; seed < 6; ++seed) {
    const ObservationData data(model.metadata.architecture, seed);
    const RiskReport report = monitor.step(data.observation());
    margins.push_back(report.margin);
    const std::size_t count = std::min<std::size_t>(margins.size(), 3);
    float sum = 0.0F;
    for (std::size_t i = margins.size() - count; i < margins.size(); ++i) sum += margins[i];
    EXPECT_NEAR(report.state_signal, sum / static_cast<float>(count), 1e-6F) << "step " << seed;
    // r = clamp((delta - signal) / 2 delta, 0, 1)
    EXPECT_FLOAT_EQ(report.risk, std::clamp((0.5F - report.state_signal) / 1.0F, 0.0F, 1.0F)) << "step " << seed;
  }
  monitor.reset();
  const ObservationData data(model.metadata.architecture, 9);
  const RiskReport first = monitor.step(data.observation());
  EXPECT_EQ(first.state_signal, first.margin) << "reset forgets the averaged margins";
}

TEST(Monitor, TheStateWatchesTheMarginAndTheWarningTheValue) {
  Model model = test_model();
  const ObservationData data(model.metadata.architecture, 4);
  const RiskReport probe = Monitor(model).step(data.observation());
  const float low = std::min(probe.margin, probe.value), high = std::max(probe.margin, probe.value);
  ASSERT_GT(high - low, 1e-3F) << "the test needs a margin and a value apart";
  // One band between the two signals for both outputs: exactly one of them is below it.
  const float middle = 0.5F * (low + high), half = 0.2F * (high - low);
  model.metadata.state_band = {middle - half, middle + half};
  model.metadata.warning_band = {middle - half, middle + half};
  const RiskReport report = Monitor(model).step(data.observation());
  EXPECT_EQ(report.margin, probe.margin);
  EXPECT_EQ(report.unsafe, probe.margin < middle) << "the state follows g_t";
  EXPECT_EQ(report.warning, probe.value < middle) << "the warning follows V_t";
  EXPECT_NE(report.unsafe, report.warning);
  EXPECT_EQ(report.state, report.unsafe ? RiskState::unsafe : RiskState::caution) << "safe now but warned is CAUTION";

  model.metadata.state_band = {low - 2.0F, low - 1.0F};  // both signals above both bands: SAFE
  model.metadata.warning_band = {low - 2.0F, low - 1.0F};
  const RiskReport safe = Monitor(model).step(data.observation());
  EXPECT_EQ(safe.state, RiskState::safe);
  EXPECT_FALSE(safe.warning);
  model.metadata.state_band = {low - 2.0F, high + 1.0F};  // inside the state's band, starting safe: CAUTION
  const RiskReport inside = Monitor(model).step(data.observation());
  EXPECT_EQ(inside.state, RiskState::caution);
  EXPECT_FALSE(inside.unsafe);
}

// Every output of a step against values computed by hand from a model whose
// g_t (0.5) and rollout margins (-0.25) are known: the margin, V_t, the state
// signal, r_t = clamp((delta - signal) / 2 delta, 0, 1), which band each
// output reads and the state that follows.
TEST(Monitor, KnownMarginsGiveTheHandComputedValueRiskAndState) {
  Model model = test::known_value_model(0.5F, -0.25F);
  model.metadata.horizon = 50;
  model.metadata.gamma = 0.97F;
  model.metadata.margin = 1.0F;
  model.metadata.state_band = {-0.1F, 0.1F};
  model.metadata.warning_band = {-0.1F, 0.1F};
  const ObservationData data(model.metadata.architecture, 2);
  Monitor monitor(model);
  const double expected_value = test::known_value(0.5F, -0.25F, 50, 0.97);  // = -0.2214 (to 4 places)
  ASSERT_NEAR(expected_value, -0.2214, 1e-4);
  for (int step = 0; step < 3; ++step) {
    const RiskReport report = monitor.step(data.observation());
    EXPECT_EQ(report.margin, 0.5F) << step;
    EXPECT_NEAR(report.value, expected_value, 1e-5) << step;
    EXPECT_EQ(report.state_signal, 0.5F);
    EXPECT_FLOAT_EQ(report.risk, 0.25F) << "(1 - 0.5) / 2";
    EXPECT_FALSE(report.unsafe) << "g_t = 0.5 is above the state's band";
    EXPECT_TRUE(report.warning) << "V_t = -0.22 is below the warning's band";
    EXPECT_EQ(report.state, RiskState::caution) << "safe now, warned";
    EXPECT_EQ(report.steps, 50);
    EXPECT_EQ(report.faults, 0U);
  }

  // Another delta scales the risk: (2 - 0.5) / 4; and a state band above g_t makes it UNSAFE.
  model.metadata.margin = 2.0F;
  model.metadata.state_band = {0.6F, 0.7F};
  model.metadata.warning_band = {-0.5F, -0.4F};
  const RiskReport other = Monitor(model).step(data.observation());
  EXPECT_FLOAT_EQ(other.risk, 0.375F);
  EXPECT_TRUE(other.unsafe);
  EXPECT_FALSE(other.warning) << "V_t = -0.22 is above this warning band";
  EXPECT_EQ(other.state, RiskState::unsafe);

  // A margin beyond +-delta clamps the risk to 0 and 1.
  model.metadata.margin = 0.25F;
  EXPECT_EQ(Monitor(model).step(data.observation()).risk, 0.0F);
  EXPECT_EQ(Monitor(test::known_value_model(-3.0F, -3.0F)).step(data.observation()).risk, 1.0F);
}

TEST(Monitor, BrokenInputsAreFaultsNeverSafe) {
  const Model model = test_model();
  Monitor monitor(model);
  ObservationData data(model.metadata.architecture, 1);
  data.ego[2] = std::nanf("");
  RiskReport report = monitor.step(data.observation());
  EXPECT_EQ(report.state, RiskState::fault);
  EXPECT_TRUE(report.faults & kFaultInputNotFinite);
  EXPECT_TRUE(report.unsafe);
  EXPECT_TRUE(report.warning) << "a fault warns too";
  EXPECT_EQ(report.risk, 1.0F);

  data.ego[2] = 0.0F;
  std::vector<const std::uint8_t*> three_views(data.pointers.begin(), data.pointers.begin() + 3);
  Observation missing = data.observation();
  missing.views = three_views;
  EXPECT_TRUE(monitor.step(missing).faults & kFaultMissingView);
  std::vector<const std::uint8_t*> null_view = data.pointers;
  null_view[1] = nullptr;
  missing.views = null_view;
  EXPECT_EQ(monitor.step(missing).state, RiskState::fault);

  EXPECT_NE(monitor.step(data.observation()).state, RiskState::fault) << "good input again: no fault";
}

TEST(Monitor, ABadPlanIsAPlanFaultAndLeavesTheLatentStateAlone) {
  const Model model = test_model();
  Monitor monitor(model);
  Monitor reference(model);
  const ObservationData data(model.metadata.architecture, 5);
  (void)monitor.step(data.observation());
  (void)reference.step(data.observation());

  std::vector<float> plan(static_cast<std::size_t>(model.metadata.horizon) * 2, 0.5F);
  plan[7] = std::nanf("");
  Observation with_plan = data.observation();
  with_plan.planned_actions = plan;
  RiskReport report = monitor.step(with_plan);
  EXPECT_EQ(report.state, RiskState::fault);
  EXPECT_EQ(report.faults, kFaultPlanInvalid);
  const std::vector<float> short_plan(10, 0.5F);
  with_plan.planned_actions = short_plan;
  EXPECT_EQ(monitor.step(with_plan).faults, kFaultPlanInvalid) << "a plan of the wrong length is refused, not ignored";

  // The refused steps did not touch the filter: the next good step matches a monitor that never saw them.
  const RiskReport after = monitor.step(data.observation());
  const RiskReport expected = reference.step(data.observation());
  EXPECT_EQ(after.margin, expected.margin);
  EXPECT_EQ(after.value, expected.value);
}

TEST(Monitor, AModelThatProducesNaNIsAFault) {
  Model model = test_model();
  model.tensors["classifier.layer3.bias"].values[0] = std::nanf("");  // in memory: files refuse NaN
  Monitor monitor(model);
  const ObservationData data(model.metadata.architecture, 2);
  for (int i = 0; i < 3; ++i) {
    const RiskReport report = monitor.step(data.observation());
    EXPECT_EQ(report.state, RiskState::fault);
    EXPECT_TRUE(report.faults & kFaultModelNotFinite);
    EXPECT_TRUE(report.unsafe);
  }
}

TEST(Monitor, ResizesCameraImagesOfAnotherSize) {
  const Model model = test_model();
  MonitorConfig config;
  config.camera_sizes.assign(4, {384, 216});
  Monitor resizing(model, config);
  Monitor at_model_size(model);

  std::mt19937 random(8);
  std::uniform_int_distribution<int> pixel(0, 255);
  std::vector<std::vector<std::uint8_t>> cameras(4, std::vector<std::uint8_t>(384 * 216 * 3));
  for (auto& image : cameras) {
    for (auto& value : image) value = static_cast<std::uint8_t>(pixel(random));
  }
  std::vector<const std::uint8_t*> camera_views, resized_views;
  std::vector<ViewResizer> resizers(4, ViewResizer(384, 216, 64));
  for (std::size_t view = 0; view < 4; ++view) {
    camera_views.push_back(cameras[view].data());
    resized_views.push_back(resizers[view].resize(cameras[view].data(), 384 * 3));
  }
  const std::vector<float> ego{10.0F, 0.0F, 0.0F, 0.0F}, action{0.0F, 0.0F};

  test::AllocationCounter counter;
  const RiskReport from_cameras = resizing.step({camera_views, ego, action, {}, 0});
  EXPECT_EQ(counter.allocations(), 0U) << "resizing happens in preallocated buffers";
  const RiskReport from_resized = at_model_size.step({resized_views, ego, action, {}, 0});
  EXPECT_NE(from_cameras.state, RiskState::fault);
  EXPECT_EQ(from_cameras.margin, from_resized.margin);
  EXPECT_EQ(from_cameras.value, from_resized.value);

  config.camera_sizes.assign(3, {384, 216});
  EXPECT_THROW(Monitor(model, config), std::invalid_argument) << "one size per view";
}

TEST(Monitor, APassedDeadlineRollsOutNothingAndSaysSo) {
  const Model model = test_model();
  Monitor monitor(model);
  const ObservationData data(model.metadata.architecture, 6);
  Observation late = data.observation();
  late.rollout_deadline_ns = 1;  // long past
  const RiskReport report = monitor.step(late);
  EXPECT_NE(report.state, RiskState::fault);
  EXPECT_EQ(report.steps, 0);
  EXPECT_TRUE(report.rollout_cut_short);
  EXPECT_EQ(report.value, report.margin) << "with no step imagined, V is the current margin";
}

/// Stands in for the CUDA engine, which needs a GPU: it runs the step it is
/// handed on a CpuEngine of its own, as Monitor's CPU path runs it, so that
/// Monitor's side of the accelerator interface (the normalised inputs, the
/// rollout's action columns, how the outputs are used) is checked on any machine.
class CpuStandInAccelerator : public StepAccelerator {
 public:
  CpuStandInAccelerator(const Model& model, int batch)
      : engine_(model, batch),
        batch_(batch),
        horizon_(model.metadata.horizon),
        h_(static_cast<std::size_t>(model.metadata.architecture.deter)),
        h_next_(h_.size()),
        z_(static_cast<std::size_t>(model.metadata.architecture.stoch)),
        embed_(static_cast<std::size_t>(model.metadata.architecture.embed)),
        columns_h_(h_.size() * static_cast<std::size_t>(batch)),
        columns_h_next_(columns_h_.size()),
        columns_z_(z_.size() * static_cast<std::size_t>(batch)),
        margins_(static_cast<std::size_t>(batch)) {}

  void reset() noexcept override {
    h_.fill(0.0F);
    z_.fill(0.0F);
  }
  bool step(const AcceleratedStepInput& in, AcceleratedStepOutput& out) noexcept override {
    engine_.encode(in.views, in.ego, embed_.data());
    engine_.transition(h_.data(), z_.data(), in.action, h_next_.data(), 1);
    h_.swap(h_next_);
    engine_.posterior(h_.data(), embed_.data(), z_.data(), nullptr);
    engine_.margin(h_.data(), z_.data(), &out.margin, 1);
    std::vector<float> sums(static_cast<std::size_t>(batch_), out.margin);
    for (int column = 0; column < batch_; ++column) {
      std::copy(h_.data(), h_.data() + h_.size(), columns_h_.data() + column * h_.size());
      std::copy(z_.data(), z_.data() + z_.size(), columns_z_.data() + column * z_.size());
    }
    const int action_dim = engine_.architecture().action_dim;
    float discount = 1.0F, discount_sum = 1.0F;
    for (int step = 0; step < horizon_; ++step) {
      const float* actions = in.rollout_actions + static_cast<std::ptrdiff_t>(step) * batch_ * action_dim;
      engine_.transition(columns_h_.data(), columns_z_.data(), actions, columns_h_next_.data(), batch_);
      columns_h_.swap(columns_h_next_);
      engine_.prior(columns_h_.data(), columns_z_.data(), nullptr, batch_);
      engine_.margin(columns_h_.data(), columns_z_.data(), margins_.data(), batch_);
      discount *= engine_.metadata().gamma;
      discount_sum += discount;
      for (int column = 0; column < batch_; ++column) sums[column] += discount * margins_[column];
    }
    out.value = sums[0] / discount_sum;
    for (int column = 1; column < batch_; ++column) out.counterfactual_values[column - 1] = sums[column] / discount_sum;
    out.state_finite = true;
    ++steps;
    return true;
  }
  [[nodiscard]] int batch() const noexcept override { return batch_; }
  [[nodiscard]] int horizon() const noexcept override { return horizon_; }
  [[nodiscard]] std::string_view name() const noexcept override { return "cpu stand-in"; }
  [[nodiscard]] std::string_view last_error() const noexcept override { return {}; }

  int steps = 0;

 private:
  CpuEngine engine_;
  int batch_, horizon_;
  AlignedBuffer h_, h_next_, z_, embed_, columns_h_, columns_h_next_, columns_z_, margins_;
};

TEST(Monitor, WithAnAcceleratorItBuildsNoCpuEngineAndHandsItTheCpuPathsInputs) {
  ModelMetadata metadata = ModelMetadata::with_identity_normalisation(ModelArchitecture{});
  metadata.horizon = 12;
  // Normalisation that changes every value: the accelerator must get them normalised as the CPU path does.
  metadata.normalisation.ego_mean = {1.0F, -0.5F, 0.25F, 2.0F};
  metadata.normalisation.ego_std = {2.0F, 0.5F, 1.5F, 4.0F};
  metadata.normalisation.action_mean = {0.3F, -0.2F};
  metadata.normalisation.action_std = {1.7F, 0.4F};
  const Model model = random_model(metadata, 11);
  Monitor on_cpu(model);
  MonitorConfig accelerated_config;
  auto accelerator =
      std::make_shared<CpuStandInAccelerator>(model, 1 + static_cast<int>(default_counterfactual_plans().size()));
  accelerated_config.accelerator = accelerator;
  Monitor accelerated(model, accelerated_config);
  ASSERT_NE(on_cpu.cpu_engine(), nullptr);
  EXPECT_EQ(accelerated.cpu_engine(), nullptr) << "the accelerator steps the model: no CPU engine is built";
  EXPECT_EQ(accelerated.engine_name(), "cpu stand-in");
  EXPECT_EQ(accelerated.counterfactual_plans().size(), default_counterfactual_plans().size());

  std::vector<float> plan(static_cast<std::size_t>(metadata.horizon) * 2);
  for (std::size_t i = 0; i < plan.size(); ++i) plan[i] = 0.1F * static_cast<float>(i % 7) - 0.3F;
  for (int tick = 0; tick < 8; ++tick) {
    SCOPED_TRACE(tick);
    const ObservationData data(model.metadata.architecture, 100 + static_cast<std::uint64_t>(tick));
    Observation observation = data.observation();
    if (tick % 2 == 1) observation.planned_actions = plan;  // the own column follows a plan
    const RiskReport expected = on_cpu.step(observation);
    const RiskReport got = accelerated.step(observation);
    EXPECT_EQ(std::memcmp(&got.margin, &expected.margin, sizeof(float)), 0) << got.margin << " vs " << expected.margin;
    EXPECT_EQ(std::memcmp(&got.value, &expected.value, sizeof(float)), 0) << got.value << " vs " << expected.value;
    ASSERT_EQ(got.counterfactual_count, expected.counterfactual_count);
    for (std::uint32_t i = 0; i < got.counterfactual_count; ++i) {
      EXPECT_EQ(std::memcmp(&got.counterfactual_values[i], &expected.counterfactual_values[i], sizeof(float)), 0);
    }
    EXPECT_EQ(got.state, expected.state);
    EXPECT_EQ(got.steps, metadata.horizon);
  }
  EXPECT_EQ(accelerator->steps, 8);
}

TEST(CpuEngine, RefusesABatchWiderThanItsKernels) {
  EXPECT_THROW(CpuEngine(test_model(), 10), std::invalid_argument);
  EXPECT_NO_THROW(CpuEngine(test_model(), 9));
}

TEST(Monitor, RefusesMoreCounterfactualPlansThanItHasRoomFor) {
  MonitorConfig config;
  config.counterfactual_plans.assign(kMaxCounterfactualPlans + 1, {"keep", {std::nanf(""), std::nanf("")}});
  EXPECT_THROW(Monitor(test_model(), config), std::invalid_argument);
  config.counterfactual_plans = {{"one value only", {1.0F}}};
  EXPECT_THROW(Monitor(test_model(), config), std::invalid_argument);
}

}  // namespace
}  // namespace lsre::models
