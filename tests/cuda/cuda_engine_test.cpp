// The CUDA engine against the CPU engine: on random weights and inputs, every
// output of Monitor (g_t, V_t over a 50-step rollout, the counterfactual
// values, the reported state) within 1e-4 relative over many steps; a NaN in
// the weights gives the same model fault; no allocation per step. These need
// a GPU and are SKIPPED with the reason without one; what runs everywhere is
// that a missing GPU is named, never silently replaced.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "allocation_counter.hpp"
#include "lsre/models/cuda_engine.hpp"
#include "lsre/models/monitor.hpp"

namespace lsre::models {
namespace {

Model test_model(std::uint64_t seed) {
  return random_model(ModelMetadata::with_identity_normalisation(ModelArchitecture{}), seed);
}

#define SKIP_WITHOUT_GPU()                                                    \
  do {                                                                        \
    if (const auto problem = cuda_device_problem()) GTEST_SKIP() << *problem; \
  } while (false)

struct RandomTicks {
  explicit RandomTicks(const ModelArchitecture& a, std::uint32_t seed) : random(seed) {
    for (int view = 0; view < a.view_count(); ++view) {
      images.emplace_back(static_cast<std::size_t>(a.image_size * a.image_size * 3));
      pointers.push_back(images.back().data());
    }
    ego.resize(static_cast<std::size_t>(a.ego_dim));
    action.resize(static_cast<std::size_t>(a.action_dim));
  }
  Observation next() {
    std::uniform_int_distribution<int> pixel(0, 255);
    std::normal_distribution<float> normal(0.0F, 1.0F);
    for (auto& image : images) {
      for (auto& value : image) value = static_cast<std::uint8_t>(pixel(random));
    }
    for (float& value : ego) value = normal(random);
    for (float& value : action) value = 0.5F * normal(random);
    return Observation{pointers, ego, action, {}, 0};
  }
  std::mt19937 random;
  std::vector<std::vector<std::uint8_t>> images;
  std::vector<const std::uint8_t*> pointers;
  std::vector<float> ego, action;
};

void expect_close(float cuda, float cpu, const char* what, int tick) {
  EXPECT_NEAR(cuda, cpu, 1e-4F * std::max(1.0F, std::abs(cpu))) << what << " at tick " << tick;
}

}  // namespace

TEST(CudaEngine, AMissingGpuIsNamedNotReplaced) {
  const auto problem = cuda_device_problem();
  if (!problem) GTEST_SKIP() << "a GPU is present: the parity tests below run instead";
  EXPECT_FALSE(problem->empty());
  try {
    CudaEngine engine(test_model(1), 4, 50);
    FAIL() << "a CudaEngine without a GPU";
  } catch (const CudaError& error) {
    EXPECT_NE(std::string(error.what()).find(*problem), std::string::npos) << error.what();
  }
}

TEST(CudaEngine, MatchesTheCpuEngineStepByStep) {
  SKIP_WITHOUT_GPU();
  const Model model = test_model(11);
  MonitorConfig cpu_config;
  MonitorConfig cuda_config;
  cuda_config.accelerator = std::make_shared<CudaEngine>(
      model, 1 + static_cast<int>(cuda_config.counterfactual_plans.size()), model.metadata.horizon);
  Monitor cpu(model, cpu_config);
  Monitor cuda(model, cuda_config);
  RandomTicks ticks(model.metadata.architecture, 5);
  for (int tick = 0; tick < 200; ++tick) {
    const Observation observation = ticks.next();
    const RiskReport a = cpu.step(observation);
    const RiskReport b = cuda.step(observation);
    expect_close(b.margin, a.margin, "g_t", tick);
    expect_close(b.value, a.value, "V_t", tick);
    ASSERT_EQ(b.counterfactual_count, a.counterfactual_count);
    for (std::uint32_t plan = 0; plan < a.counterfactual_count; ++plan) {
      expect_close(b.counterfactual_values[plan], a.counterfactual_values[plan], "counterfactual V", tick);
    }
    EXPECT_EQ(b.steps, 50);
    EXPECT_EQ(b.faults, a.faults) << tick;
  }
  cpu.reset();
  cuda.reset();
  const Observation observation = ticks.next();
  expect_close(cuda.step(observation).margin, cpu.step(observation).margin, "g_t after reset", 0);
}

TEST(CudaEngine, ANotFiniteModelIsAFaultAsOnTheCpu) {
  SKIP_WITHOUT_GPU();
  Model model = test_model(3);
  model.tensors.at("classifier.layer1.weight").values[0] = std::nanf("");
  MonitorConfig config;
  config.accelerator = std::make_shared<CudaEngine>(model, 1 + static_cast<int>(config.counterfactual_plans.size()),
                                                    model.metadata.horizon);
  Monitor monitor(model, config);
  RandomTicks ticks(model.metadata.architecture, 9);
  const RiskReport report = monitor.step(ticks.next());
  EXPECT_EQ(report.state, RiskState::fault);
  EXPECT_TRUE(report.unsafe);
  EXPECT_NE(report.faults & kFaultModelNotFinite, 0U);
}

TEST(CudaEngine, AStepAllocatesNothing) {
  SKIP_WITHOUT_GPU();
  const Model model = test_model(4);
  MonitorConfig config;
  config.accelerator = std::make_shared<CudaEngine>(model, 1 + static_cast<int>(config.counterfactual_plans.size()),
                                                    model.metadata.horizon);
  Monitor monitor(model, config);
  RandomTicks ticks(model.metadata.architecture, 2);
  const Observation observation = ticks.next();
  (void)monitor.step(observation);
  test::AllocationCounter counter;
  for (int tick = 0; tick < 1000; ++tick) (void)monitor.step(observation);
  EXPECT_EQ(counter.allocations(), 0U);
}

}  // namespace lsre::models
