// `lsre bench model` (see bench_model.hpp).
#include "bench_model.hpp"

#include <Eigen/Dense>
#include <chrono>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "lsre/models/monitor.hpp"
#include "lsre/rt/latency_histogram.hpp"
#include "lsre/rt/monotonic_clock.hpp"
#include "lsre/rt/process_setup.hpp"
#include "progress_line.hpp"

#ifdef LSRE_BENCH_WITH_TORCH
#include "lsre/models/torch/world_model.hpp"
#endif
#ifdef LSRE_BENCH_WITH_CUDA
#include "lsre/models/cuda_engine.hpp"
#endif

namespace lsre::tools {
namespace {

struct ModelBenchOptions {
  std::string model_path;  // empty: random weights, default architecture
  int ticks = 1000;
  int plans = 3;
  int cpu = 1;  // CPU 0 takes most interrupts on the build machines
  bool with_torch = true;
  std::string engine = "cpu";  // cpu, cuda or both
};

/// Per-stage latency of one engine.
struct StageHistograms {
  rt::LatencyHistogram encode, filter, rollout, total;
};

/// Multiply-adds of one step: the encoder once, the filter step once, and
/// `horizon` rollout steps for `batch` columns.
double step_flops(const models::ModelArchitecture& a, int horizon, int batch) {
  double macs = 0;
  int in_channels = 3;
  for (std::size_t i = 0; i < a.channels.size(); ++i) {
    const double side = a.conv_output_side(i);
    macs += a.view_count() * side * side * a.channels[i] * in_channels * a.kernel * a.kernel;
    in_channels = a.channels[i];
  }
  macs += static_cast<double>(a.encoder_features()) * a.embed;
  const double transition = (a.stoch + a.action_dim) * a.hidden + (a.hidden + a.deter) * 3.0 * a.deter;
  const double prior_mean = a.deter * a.hidden + a.hidden * a.stoch;  // the rollout needs no std
  double classifier = 0;
  int inputs = a.feature_size();
  for (int width : a.classifier_hidden) {
    classifier += inputs * width;
    inputs = width;
  }
  classifier += inputs;
  const double posterior = (a.deter + a.embed) * a.hidden + a.hidden * 2.0 * a.stoch;
  macs += transition + posterior + classifier * (a.state_classifier ? 2 : 1);  // the state's own classifier too
  macs += static_cast<double>(horizon) * batch * (transition + prior_mean + classifier);
  return 2.0 * macs;
}

/// Single-core float GEMM rate of this machine (Eigen, 512^3, best of 20).
double measured_gemm_peak_gflops() {
  using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;
  const Matrix a = Matrix::Random(512, 512), b = Matrix::Random(512, 512);
  Matrix c(512, 512);
  double best = 1e30;
  for (int i = 0; i < 20; ++i) {
    const std::int64_t start = rt::monotonic_now_ns();
    c.noalias() = a * b;
    best = std::min(best, static_cast<double>(rt::monotonic_now_ns() - start));
  }
  return 2.0 * 512 * 512 * 512 / best;
}

/// Random camera-like views, a fixed ego state and action.
struct SyntheticInput {
  explicit SyntheticInput(const models::ModelArchitecture& a) {
    std::mt19937 random(1);
    std::uniform_int_distribution<int> pixel(0, 255);
    for (int view = 0; view < a.view_count(); ++view) {
      images.emplace_back(static_cast<std::size_t>(a.image_size * a.image_size * 3));
      for (auto& value : images.back()) value = static_cast<std::uint8_t>(pixel(random));
      pointers.push_back(images.back().data());
    }
    ego.assign(static_cast<std::size_t>(a.ego_dim), 0.5F);
    action.assign(static_cast<std::size_t>(a.action_dim), 0.1F);
  }
  std::vector<std::vector<std::uint8_t>> images;
  std::vector<const std::uint8_t*> pointers;
  std::vector<float> ego, action;
};

models::MonitorConfig bench_monitor_config(const ModelBenchOptions& options) {
  models::MonitorConfig config;
  config.counterfactual_plans.resize(0);
  const auto defaults = models::default_counterfactual_plans();
  for (int i = 0; i < options.plans; ++i) {
    config.counterfactual_plans.push_back(defaults[static_cast<std::size_t>(i) % defaults.size()]);
  }
  return config;
}

/// Monitor::step on the CPU engine, or on `accelerator` when given.
void run_lsre(const models::Model& model, const ModelBenchOptions& options, const SyntheticInput& input,
              StageHistograms& out, std::shared_ptr<models::StepAccelerator> accelerator = nullptr) {
  models::MonitorConfig config = bench_monitor_config(options);
  config.accelerator = std::move(accelerator);
  models::Monitor monitor(model, config);
  const models::Observation observation{input.pointers, input.ego, input.action, {}, 0};
  for (int i = 0; i < 20; ++i) (void)monitor.step(observation);  // warm caches and pages
  if (const models::CpuEngine* engine_on_cpu = monitor.cpu_engine(); engine_on_cpu != nullptr) {
    const models::CpuEngine& engine = *engine_on_cpu;
    std::printf("cpu engine memory: %.1f MiB, %.1f MiB of it on huge pages\n",
                static_cast<double>(engine.arena_bytes()) / (1 << 20),
                static_cast<double>(engine.huge_page_bytes()) / (1 << 20));
  }
  ProgressLine progress("lsre engine", options.ticks, "ticks");
  for (int tick = 0; tick < options.ticks; ++tick) {
    const models::RiskReport report = monitor.step(observation);
    out.encode.record(report.timings.encode_ns);
    out.filter.record(report.timings.filter_ns);
    out.rollout.record(report.timings.rollout_ns);
    out.total.record(report.timings.total_ns);
    if (tick % 50 == 0) progress.update(tick, "");
  }
  progress.finish("");
}

#ifdef LSRE_BENCH_WITH_TORCH
void run_torch(const models::Model& model, const ModelBenchOptions& options, const SyntheticInput& input,
               StageHistograms& out) {
  namespace reference = models::torch_reference;
  torch::set_num_threads(1);
  torch::NoGradGuard no_grad;
  const models::ModelArchitecture& a = model.metadata.architecture;
  reference::WorldModel module(a);
  reference::load_weights(module, model);
  module->eval();
  const int batch = 1 + options.plans;

  torch::Tensor views = torch::empty({1, a.view_count(), a.image_size, a.image_size, 3}, torch::kUInt8);
  for (int view = 0; view < a.view_count(); ++view) {
    std::memcpy(views[0][view].data_ptr<std::uint8_t>(), input.images[static_cast<std::size_t>(view)].data(),
                input.images[static_cast<std::size_t>(view)].size());
  }
  const torch::Tensor ego = torch::tensor(input.ego).reshape({1, a.ego_dim});
  const torch::Tensor action = torch::tensor(input.action).reshape({1, a.action_dim});
  const torch::Tensor actions = action.repeat({batch, 1});
  torch::Tensor h = torch::zeros({1, a.deter});
  torch::Tensor z = torch::zeros({1, a.stoch});

  ProgressLine progress("libtorch", options.ticks + 20, "ticks");
  for (int tick = 0; tick < options.ticks + 20; ++tick) {
    const std::int64_t start = rt::monotonic_now_ns();
    const torch::Tensor embed = module->encoder->forward(reference::normalise_views(views), ego);
    const std::int64_t encoded = rt::monotonic_now_ns();
    h = module->rssm->transition(h, z, action);
    z = module->rssm->posterior(h, embed).mean;
    const torch::Tensor margin = module->classifier->forward(torch::cat({h, z}, 1));
    if (module->state_classifier) (void)module->state_classifier->forward(torch::cat({h, z}, 1)).data_ptr<float>();
    const std::int64_t filtered = rt::monotonic_now_ns();
    torch::Tensor rollout_h = h.repeat({batch, 1});
    torch::Tensor rollout_z = z.repeat({batch, 1});
    torch::Tensor sum = margin.repeat({batch});
    double discount = 1.0;
    for (int step = 0; step < model.metadata.horizon; ++step) {
      rollout_h = module->rssm->transition(rollout_h, rollout_z, actions);
      rollout_z = module->rssm->prior(rollout_h).mean;
      discount *= model.metadata.gamma;
      sum = sum + discount * module->classifier->forward(torch::cat({rollout_h, rollout_z}, 1));
    }
    (void)sum.data_ptr<float>();
    const std::int64_t rolled_out = rt::monotonic_now_ns();
    if (tick >= 20) {
      out.encode.record(encoded - start);
      out.filter.record(filtered - encoded);
      out.rollout.record(rolled_out - filtered);
      out.total.record(rolled_out - start);
    }
    if (tick % 50 == 0) progress.update(tick, "");
  }
  progress.finish("");
}
#endif

#ifdef LSRE_BENCH_WITH_CUDA
/// The CUDA engine: Monitor::step through it (host wall time), then the
/// engine alone for its device time between CUDA events.
bool run_cuda(const models::Model& model, const ModelBenchOptions& options, const SyntheticInput& input,
              StageHistograms& host, rt::LatencyHistogram& device, std::string& name) {
  if (const auto problem = models::cuda_device_problem()) {
    std::printf("cuda engine: not run (%s)\n", problem->c_str());
    return false;
  }
  const auto engine = std::make_shared<models::CudaEngine>(model, 1 + options.plans, model.metadata.horizon);
  name = std::string(engine->name());
  run_lsre(model, options, input, host, engine);
  const models::ModelArchitecture& a = model.metadata.architecture;
  const std::vector<float> actions(
      static_cast<std::size_t>(model.metadata.horizon) * (1 + options.plans) * a.action_dim, 0.1F);
  const models::AcceleratedStepInput in{input.pointers, input.ego.data(), input.action.data(), actions.data()};
  models::AcceleratedStepOutput out;
  for (int tick = 0; tick < options.ticks; ++tick) {
    if (!engine->step(in, out)) throw models::CudaError("CudaEngine::step: " + std::string(engine->last_error()));
    device.record(static_cast<std::int64_t>(out.device_ms * 1e6F));
  }
  return true;
}
#endif

void print_row(const char* engine, const char* stage, const rt::LatencyHistogram& histogram) {
  std::printf("| %-8s | %-14s | %9.3f | %9.3f |\n", engine, stage,
              static_cast<double>(histogram.quantile_ns(0.5)) / 1e6,
              static_cast<double>(histogram.quantile_ns(0.99)) / 1e6);
}

void print_engine(const char* engine, const StageHistograms& stages) {
  print_row(engine, "encode", stages.encode);
  print_row(engine, "filter", stages.filter);
  print_row(engine, "rollout", stages.rollout);
  print_row(engine, "whole step", stages.total);
}

int run(const ModelBenchOptions& options) {
  const models::Model model =
      options.model_path.empty()
          ? models::random_model(models::ModelMetadata::with_identity_normalisation(models::ModelArchitecture{}), 1)
          : models::load_model(options.model_path);
  const models::ModelArchitecture& a = model.metadata.architecture;
  const SyntheticInput input(a);
  const int pinned[] = {options.cpu};
  (void)rt::setup::set_cpu_affinity(pinned);  // one core, as the daemon's tick

  std::printf("lsre bench model: %s, K = %d, %d counterfactual plans, %d ticks, one thread on CPU %d\n",
              options.model_path.empty() ? "random weights (default architecture)" : options.model_path.c_str(),
              model.metadata.horizon, options.plans, options.ticks, options.cpu);
  const double peak = measured_gemm_peak_gflops();
  StageHistograms lsre;
  const bool cpu_ran = options.engine != "cuda";
  if (cpu_ran) run_lsre(model, options, input, lsre);
#ifdef LSRE_BENCH_WITH_CUDA
  StageHistograms cuda_host;
  rt::LatencyHistogram cuda_device;
  std::string cuda_name;
  const bool cuda_ran = options.engine != "cpu" && run_cuda(model, options, input, cuda_host, cuda_device, cuda_name);
#else
  if (options.engine != "cpu") std::printf("cuda engine: not run (built without LSRE_WITH_CUDA)\n");
#endif
#ifdef LSRE_BENCH_WITH_TORCH
  StageHistograms torch_stages;
  const bool torch_ran = options.with_torch && cpu_ran;
  if (torch_ran) run_torch(model, options, input, torch_stages);
#else
  const bool torch_ran = false;
#endif

  std::printf(
      "\n| engine   | stage          | median ms |    p99 ms "
      "|\n|----------|----------------|-----------|-----------|\n");
  if (cpu_ran) print_engine("lsre cpu", lsre);
#ifdef LSRE_BENCH_WITH_CUDA
  if (cuda_ran) {
    print_row("cuda", "whole step", cuda_host.total);
    print_row("cuda", "device (graph)", cuda_device);
    std::printf("\ncuda engine: %s", cuda_name.c_str());
    if (cpu_ran) {
      std::printf(
          ", lsre cpu / cuda, whole step median: %.2fx",
          static_cast<double>(lsre.total.quantile_ns(0.5)) / static_cast<double>(cuda_host.total.quantile_ns(0.5)));
    }
    std::printf("\n");
  }
#endif
  if (!cpu_ran) return 0;
#ifdef LSRE_BENCH_WITH_TORCH
  if (torch_ran) print_engine("libtorch", torch_stages);
#endif
  const double flops = step_flops(a, model.metadata.horizon, 1 + options.plans);
  const double median_ns = static_cast<double>(lsre.total.quantile_ns(0.5));
  std::printf(
      "\nwork per step: %.1f MFLOP; lsre cpu achieves %.1f GFLOP/s, %.0f %% of this core's GEMM peak (%.1f GFLOP/s)\n",
      flops / 1e6, flops / median_ns, 100.0 * flops / median_ns / peak, peak);
#ifdef LSRE_BENCH_WITH_TORCH
  if (torch_ran) {
    std::printf("libtorch / lsre cpu, whole step median: %.2fx\n",
                static_cast<double>(torch_stages.total.quantile_ns(0.5)) / median_ns);
  }
#endif
  if (!torch_ran)
    std::printf("libtorch peer: not run (%s)\n", options.with_torch ? "built without LSRE_WITH_TORCH" : "--no-torch");
  return 0;
}

}  // namespace

void add_bench_model_command(CLI::App& bench, int& exit_code) {
  auto options = std::make_shared<ModelBenchOptions>();
  CLI::App* command = bench.add_subcommand("model", "Time Monitor::step per stage, against libtorch on the same model");
  command->add_option("--model", options->model_path, "Model file (default: random weights, default architecture)");
  command->add_option("--ticks", options->ticks, "Steps to time")->check(CLI::Range(1, 1000000))->capture_default_str();
  command->add_option("--plans", options->plans, "Counterfactual plans rolled out beside the own one")
      ->check(CLI::Range(0, static_cast<int>(models::kMaxCounterfactualPlans)))
      ->capture_default_str();
  command->add_option("--cpu", options->cpu, "CPU to pin the benchmark thread to")
      ->check(CLI::Range(0, 1023))
      ->capture_default_str();
  command->add_flag("!--no-torch", options->with_torch, "Skip the libtorch peer");
  command->add_option("--engine", options->engine, "cpu, cuda, or both in one run")
      ->check(CLI::IsMember({"cpu", "cuda", "both"}))
      ->capture_default_str();
  command->callback([options, &exit_code] {
    try {
      exit_code = run(*options);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "lsre bench model: %s\n", error.what());
      exit_code = 2;
    }
  });
}

}  // namespace lsre::tools
