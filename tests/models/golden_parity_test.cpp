// The CPU engine against libtorch outputs committed in tests/models/golden/
// (written by make_golden.cpp): the parity checks that run in every build,
// with or without libtorch.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "golden_case.hpp"
#include "lsre/models/cpu_engine.hpp"
#include "lsre/models/rollout.hpp"
#include "lsre/models/safetensors.hpp"
#include "parity.hpp"

namespace lsre::models {
namespace {

class GoldenParity : public ::testing::Test {
 protected:
  GoldenParity()
      : model_(load_model(std::string(LSRE_GOLDEN_DIR) + "/" + test::kGoldenModelFile)),
        tensors_(read_safetensors(std::string(LSRE_GOLDEN_DIR) + "/" + test::kGoldenTensorsFile)),
        engine_(model_, test::kGoldenBatch) {}

  std::vector<float> tensor(const std::string& name) const {
    const SafetensorsEntry& entry = tensors_.tensors.at(name);
    std::vector<float> values((entry.end - entry.begin) / sizeof(float));
    std::memcpy(values.data(), tensors_.data.data() + entry.begin, entry.end - entry.begin);
    return values;
  }
  const ModelArchitecture& a() const { return model_.metadata.architecture; }

  Model model_;
  SafetensorsFile tensors_;
  CpuEngine engine_;
};

TEST_F(GoldenParity, EncoderMatches) {
  const std::vector<float> views_float = tensor("input.views");
  std::vector<std::uint8_t> views(views_float.begin(), views_float.end());
  std::vector<const std::uint8_t*> pointers;
  const std::size_t per_view = static_cast<std::size_t>(a().image_size * a().image_size * 3);
  for (int view = 0; view < a().view_count(); ++view) pointers.push_back(views.data() + view * per_view);
  std::vector<float> embed(static_cast<std::size_t>(a().embed));
  engine_.encode(pointers, tensor("input.ego").data(), embed.data());
  EXPECT_TRUE(test::within_relative(embed, tensor("expected.embed")));
}

TEST_F(GoldenParity, RssmHeadsAndClassifierMatch) {
  const std::vector<float> h = tensor("input.h"), z = tensor("input.z"), action = tensor("input.action");
  const int batch = test::kGoldenBatch;
  std::vector<float> next(h.size());
  engine_.transition(h.data(), z.data(), action.data(), next.data(), batch);
  EXPECT_TRUE(test::within_relative(next, tensor("expected.transition"))) << "transition";

  std::vector<float> mean(z.size()), std(z.size());
  engine_.prior(h.data(), mean.data(), std.data(), batch);
  EXPECT_TRUE(test::within_relative(mean, tensor("expected.prior_mean"))) << "prior mean";
  EXPECT_TRUE(test::within_relative(std, tensor("expected.prior_std"))) << "prior std";

  std::vector<float> posterior_mean(static_cast<std::size_t>(a().stoch)), posterior_std(posterior_mean.size());
  engine_.posterior(h.data(), tensor("input.embed").data(), posterior_mean.data(), posterior_std.data());
  EXPECT_TRUE(test::within_relative(posterior_mean, tensor("expected.posterior_mean"))) << "posterior mean";
  EXPECT_TRUE(test::within_relative(posterior_std, tensor("expected.posterior_std"))) << "posterior std";

  std::vector<float> margin(static_cast<std::size_t>(batch));
  engine_.margin(h.data(), z.data(), margin.data(), batch);
  EXPECT_TRUE(test::within_relative(margin, tensor("expected.margin"))) << "margin";
}

TEST_F(GoldenParity, FiftyStepValueMatches) {
  const std::vector<float> h = tensor("input.h"), z = tensor("input.z"), action = tensor("input.action");
  Rollout rollout(engine_, {});
  float margin_now = 0.0F;
  engine_.margin(h.data(), z.data(), &margin_now, 1);
  const RolloutResult result = rollout.run(h.data(), z.data(), margin_now, action.data(), {}, test::kGoldenHorizon, 0);
  ASSERT_EQ(result.steps, test::kGoldenHorizon);
  const float value = result.value;
  EXPECT_TRUE(test::within_relative(std::span<const float>(&value, 1), tensor("expected.value")));
}

}  // namespace
}  // namespace lsre::models
