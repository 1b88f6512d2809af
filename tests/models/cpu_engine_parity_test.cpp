// CpuEngine against the libtorch modules on random weights and inputs: every
// stage within 1e-4 relative, float32, for batch 1 and for a batch of plans.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "lsre/models/cpu_engine.hpp"
#include "lsre/models/monitor.hpp"
#include "lsre/models/torch/world_model.hpp"
#include "parity.hpp"

namespace lsre::models {
namespace {

namespace reference = torch_reference;

std::span<const float> span_of(const torch::Tensor& tensor) {
  return {tensor.data_ptr<float>(), static_cast<std::size_t>(tensor.numel())};
}

/// Column-major [size][batch] from a torch [batch][size] tensor (the same bytes).
torch::Tensor contiguous(const torch::Tensor& tensor) { return tensor.contiguous(); }

class CpuEngineParity : public ::testing::Test {
 protected:
  static constexpr int kBatch = 3;

  CpuEngineParity()
      : model_(random_model(ModelMetadata::with_identity_normalisation(ModelArchitecture{}), 11)),
        engine_(model_, kBatch),
        module_(model_.metadata.architecture) {
    reference::load_weights(module_, model_);
    module_->eval();
    torch::manual_seed(5);
  }

  const ModelArchitecture& a() const { return model_.metadata.architecture; }

  Model model_;
  CpuEngine engine_;
  reference::WorldModel module_;
  torch::NoGradGuard no_grad_;
};

TEST_F(CpuEngineParity, EncoderMatchesLibtorch) {
  const torch::Tensor views =
      torch::randint(0, 256, {1, a().view_count(), a().image_size, a().image_size, 3}, torch::kUInt8);
  const torch::Tensor ego = torch::randn({1, a().ego_dim});
  const torch::Tensor expected = module_->encoder->forward(reference::normalise_views(views), ego);

  std::vector<const std::uint8_t*> view_pointers;
  for (int view = 0; view < a().view_count(); ++view) view_pointers.push_back(views[0][view].data_ptr<std::uint8_t>());
  std::vector<float> embed(static_cast<std::size_t>(a().embed));
  engine_.encode(view_pointers, ego.data_ptr<float>(), embed.data());
  EXPECT_TRUE(test::within_relative(embed, span_of(expected)));
}

// The conv kernel's tiles and partial weight vectors: channel counts that are
// not multiples of 16, odd sides, tiles that run across rows and views.
TEST(CpuEngineConvParity, EncoderMatchesLibtorchForOddSizes) {
  ModelArchitecture odd;
  odd.views = {"front", "rear"};
  odd.image_size = 23;
  odd.channels = {5, 20, 33};
  odd.kernel = 3;
  odd.stride = 2;
  ModelArchitecture stride_one = odd;
  stride_one.views = {"front", "left", "right"};
  stride_one.image_size = 12;
  stride_one.channels = {16, 7, 48};
  stride_one.kernel = 4;
  stride_one.stride = 1;
  torch::NoGradGuard no_grad;
  for (const ModelArchitecture& a : {odd, stride_one}) {
    ASSERT_EQ(a.problem(), "");
    const Model model = random_model(ModelMetadata::with_identity_normalisation(a), 3);
    CpuEngine engine(model);
    reference::WorldModel module(a);
    reference::load_weights(module, model);
    module->eval();
    const torch::Tensor views =
        torch::randint(0, 256, {1, a.view_count(), a.image_size, a.image_size, 3}, torch::kUInt8);
    const torch::Tensor ego = torch::randn({1, a.ego_dim});
    const torch::Tensor expected = module->encoder->forward(reference::normalise_views(views), ego);
    std::vector<const std::uint8_t*> view_pointers;
    for (int view = 0; view < a.view_count(); ++view) view_pointers.push_back(views[0][view].data_ptr<std::uint8_t>());
    std::vector<float> embed(static_cast<std::size_t>(a.embed));
    engine.encode(view_pointers, ego.data_ptr<float>(), embed.data());
    EXPECT_TRUE(test::within_relative(embed, span_of(expected))) << a.image_size << " px, stride " << a.stride;
  }
}

// The rollout's mean-only prior cuts the head to its first stoch rows, which
// for stoch = 17 ends inside a weight panel; nothing is written past the means.
TEST(CpuEngineOddStochParity, PriorMeanAloneMatchesLibtorchAndStaysInItsBuffer) {
  ModelArchitecture a;
  a.stoch = 17;
  const Model model = random_model(ModelMetadata::with_identity_normalisation(a), 4);
  constexpr int kColumns = 3;
  CpuEngine engine(model, kColumns);
  reference::WorldModel module(a);
  reference::load_weights(module, model);
  module->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor h = torch::randn({kColumns, a.deter});
  const torch::Tensor expected = module->rssm->prior(h).mean.contiguous();
  for (const int batch : {1, kColumns}) {
    const auto means = static_cast<std::size_t>(a.stoch * batch);
    std::vector<float> mean(means + 16, std::nanf(""));
    engine.prior(h.data_ptr<float>(), mean.data(), nullptr, batch);
    EXPECT_TRUE(test::within_relative(std::span<const float>(mean.data(), means),
                                      std::span<const float>(expected.data_ptr<float>(), means)))
        << "batch " << batch;
    for (std::size_t i = means; i < mean.size(); ++i)
      EXPECT_TRUE(std::isnan(mean[i])) << "wrote past the means at " << i;
  }
}

TEST_F(CpuEngineParity, TransitionPriorAndMarginMatchLibtorchForABatch) {
  const torch::Tensor h = torch::randn({kBatch, a().deter});
  const torch::Tensor z = torch::randn({kBatch, a().stoch});
  const torch::Tensor action = torch::randn({kBatch, a().action_dim});

  const torch::Tensor expected_h = contiguous(module_->rssm->transition(h, z, action));
  std::vector<float> h_out(static_cast<std::size_t>(a().deter * kBatch));
  engine_.transition(h.data_ptr<float>(), z.data_ptr<float>(), action.data_ptr<float>(), h_out.data(), kBatch);
  EXPECT_TRUE(test::within_relative(h_out, span_of(expected_h))) << "transition";

  const reference::Gaussian expected_prior = module_->rssm->prior(h);
  std::vector<float> mean(static_cast<std::size_t>(a().stoch * kBatch)), std(mean.size());
  engine_.prior(h.data_ptr<float>(), mean.data(), std.data(), kBatch);
  EXPECT_TRUE(test::within_relative(mean, span_of(contiguous(expected_prior.mean)))) << "prior mean";
  EXPECT_TRUE(test::within_relative(std, span_of(contiguous(expected_prior.std)))) << "prior std";
  // The rollout asks for the mean alone, which computes only the head's mean rows.
  std::vector<float> mean_only(mean.size());
  engine_.prior(h.data_ptr<float>(), mean_only.data(), nullptr, kBatch);
  EXPECT_TRUE(test::within_relative(mean_only, span_of(contiguous(expected_prior.mean)))) << "prior mean alone";
  engine_.prior(h.data_ptr<float>(), mean_only.data(), nullptr, 1);
  EXPECT_TRUE(test::within_relative(std::span<const float>(mean_only.data(), static_cast<std::size_t>(a().stoch)),
                                    span_of(contiguous(expected_prior.mean[0]))))
      << "prior mean alone, one column";

  const torch::Tensor expected_g = module_->classifier->forward(torch::cat({h, z}, 1));
  std::vector<float> g(kBatch);
  engine_.margin(h.data_ptr<float>(), z.data_ptr<float>(), g.data(), kBatch);
  EXPECT_TRUE(test::within_relative(g, span_of(expected_g))) << "margin";
}

TEST_F(CpuEngineParity, PosteriorMatchesLibtorch) {
  const torch::Tensor h = torch::randn({1, a().deter});
  const torch::Tensor embed = torch::randn({1, a().embed});
  const reference::Gaussian expected = module_->rssm->posterior(h, embed);
  std::vector<float> mean(static_cast<std::size_t>(a().stoch)), std(mean.size());
  engine_.posterior(h.data_ptr<float>(), embed.data_ptr<float>(), mean.data(), std.data());
  EXPECT_TRUE(test::within_relative(mean, span_of(expected.mean)));
  EXPECT_TRUE(test::within_relative(std, span_of(expected.std)));
}

TEST_F(CpuEngineParity, BatchOfOneEqualsEachColumnOfABatch) {
  const torch::Tensor h = torch::randn({kBatch, a().deter});
  const torch::Tensor z = torch::randn({kBatch, a().stoch});
  const torch::Tensor action = torch::randn({kBatch, a().action_dim});
  std::vector<float> batched(static_cast<std::size_t>(a().deter * kBatch));
  engine_.transition(h.data_ptr<float>(), z.data_ptr<float>(), action.data_ptr<float>(), batched.data(), kBatch);
  for (int column = 0; column < kBatch; ++column) {
    std::vector<float> single(static_cast<std::size_t>(a().deter));
    engine_.transition(h[column].data_ptr<float>(), z[column].data_ptr<float>(), action[column].data_ptr<float>(),
                       single.data(), 1);
    const std::span<const float> column_values(batched.data() + column * a().deter, single.size());
    EXPECT_TRUE(test::within_relative(single, column_values, 1e-6)) << "column " << column;
  }
}

/// V over a prior-mean rollout of `horizon` steps with `action` held, in libtorch.
torch::Tensor reference_value(reference::WorldModel& module, torch::Tensor h, torch::Tensor z,
                              const torch::Tensor& action, int horizon, double gamma) {
  torch::Tensor sum = module->classifier->forward(torch::cat({h, z}, 1));
  double discount = 1.0;
  double weights = 1.0;
  for (int step = 0; step < horizon; ++step) {
    h = module->rssm->transition(h, z, action);
    z = module->rssm->prior(h).mean;
    discount *= gamma;
    weights += discount;
    sum = sum + discount * module->classifier->forward(torch::cat({h, z}, 1));
  }
  return sum / weights;
}

TEST_F(CpuEngineParity, FiftyStepRolloutValueMatchesLibtorch) {
  const torch::Tensor h = torch::randn({1, a().deter});
  const torch::Tensor z = torch::randn({1, a().stoch});
  const torch::Tensor action = torch::randn({1, a().action_dim});
  const torch::Tensor expected = reference_value(module_, h, z, action, 50, model_.metadata.gamma);

  CpuEngine engine(model_, 1);
  Rollout rollout(engine, {});
  float margin_now = 0.0F;
  engine.margin(h.data_ptr<float>(), z.data_ptr<float>(), &margin_now, 1);
  // The action is already normalised: identity normalisation makes raw == normalised.
  const RolloutResult result =
      rollout.run(h.data_ptr<float>(), z.data_ptr<float>(), margin_now, action.data_ptr<float>(), {}, 50, 0);
  ASSERT_EQ(result.steps, 50);
  const float value = result.value;
  EXPECT_TRUE(test::within_relative(std::span<const float>(&value, 1), span_of(expected)));
}

TEST_F(CpuEngineParity, AMonitorStepMatchesLibtorchEndToEnd) {
  const torch::Tensor views =
      torch::randint(0, 256, {1, a().view_count(), a().image_size, a().image_size, 3}, torch::kUInt8);
  const torch::Tensor ego = torch::randn({1, a().ego_dim});
  const torch::Tensor action = torch::randn({1, a().action_dim});

  // From the zero state: transition with the action, posterior with the embedding.
  const torch::Tensor h = module_->rssm->transition(torch::zeros({1, a().deter}), torch::zeros({1, a().stoch}), action);
  const torch::Tensor embed = module_->encoder->forward(reference::normalise_views(views), ego);
  const torch::Tensor z = module_->rssm->posterior(h, embed).mean;
  const torch::Tensor margin = module_->classifier->forward(torch::cat({h, z}, 1));
  const torch::Tensor value = reference_value(module_, h, z, action, model_.metadata.horizon, model_.metadata.gamma);

  Monitor monitor(model_);
  std::vector<const std::uint8_t*> view_pointers;
  for (int view = 0; view < a().view_count(); ++view) view_pointers.push_back(views[0][view].data_ptr<std::uint8_t>());
  const RiskReport report = monitor.step({view_pointers, span_of(ego), span_of(action), {}, 0});
  EXPECT_TRUE(test::within_relative(std::span<const float>(&report.margin, 1), span_of(margin))) << "g_t";
  EXPECT_TRUE(test::within_relative(std::span<const float>(&report.value, 1), span_of(value))) << "V_t";
}

TEST(CpuEngineStateClassifierParity, TheStateTakesItsOwnClassifierAndVtTheRollouts) {
  ModelArchitecture architecture;
  architecture.state_classifier = true;
  Model model = random_model(ModelMetadata::with_identity_normalisation(architecture), 12);
  // A short rollout, so that V_t's first term weighs a third of it: a wrong
  // classifier there moves V_t far beyond the tolerance.
  model.metadata.horizon = 2;
  reference::WorldModel module(architecture);
  reference::load_weights(module, model);
  module->eval();
  torch::NoGradGuard no_grad;
  torch::manual_seed(6);
  const torch::Tensor views = torch::randint(0, 256, {1, 4, 64, 64, 3}, torch::kUInt8);
  const torch::Tensor ego = torch::randn({1, architecture.ego_dim});
  const torch::Tensor action = torch::randn({1, architecture.action_dim});

  const torch::Tensor h =
      module->rssm->transition(torch::zeros({1, architecture.deter}), torch::zeros({1, architecture.stoch}), action);
  const torch::Tensor z =
      module->rssm->posterior(h, module->encoder->forward(reference::normalise_views(views), ego)).mean;
  const torch::Tensor state_margin = module->state_classifier->forward(torch::cat({h, z}, 1));
  const torch::Tensor rollout_margin = module->classifier->forward(torch::cat({h, z}, 1));
  ASSERT_GT(std::abs(state_margin.item<float>() - rollout_margin.item<float>()), 0.01)
      << "random weights: the two classifiers must differ for the test to tell them apart";
  const torch::Tensor value = reference_value(module, h, z, action, model.metadata.horizon, model.metadata.gamma);

  Monitor monitor(model);
  std::vector<const std::uint8_t*> view_pointers;
  for (int view = 0; view < 4; ++view) view_pointers.push_back(views[0][view].data_ptr<std::uint8_t>());
  const RiskReport report = monitor.step({view_pointers, span_of(ego), span_of(action), {}, 0});
  EXPECT_TRUE(test::within_relative(std::span<const float>(&report.margin, 1), span_of(state_margin)))
      << "g_t is the state classifier's";
  EXPECT_TRUE(test::within_relative(std::span<const float>(&report.value, 1), span_of(value)))
      << "V_t is the rollout classifier's, its first term included";
}

}  // namespace
}  // namespace lsre::models
