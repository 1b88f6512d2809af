// Writes the golden parity files (see golden_case.hpp) from libtorch:
//   models_make_golden DIRECTORY
// Run by the `golden` build target when the engine's reference changes.
#include <cstdio>
#include <string>
#include <vector>

#include "golden_case.hpp"
#include "lsre/models/safetensors.hpp"
#include "lsre/models/torch/world_model.hpp"

using namespace lsre;
namespace reference = models::torch_reference;

namespace {

struct Named {
  std::string name;
  torch::Tensor tensor;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIRECTORY\n", argv[0]);
    return 2;
  }
  const std::string directory = argv[1];
  torch::NoGradGuard no_grad;
  torch::manual_seed(42);
  models::ModelMetadata metadata = models::ModelMetadata::with_identity_normalisation(test::golden_architecture());
  metadata.name = "golden";
  metadata.horizon = test::kGoldenHorizon;
  const models::Model model = models::random_model(metadata, 42);
  models::save_model(directory + "/" + test::kGoldenModelFile, model);

  const models::ModelArchitecture& a = metadata.architecture;
  reference::WorldModel module(a);
  reference::load_weights(module, model);
  const int batch = test::kGoldenBatch;

  const torch::Tensor views = torch::randint(0, 256, {1, a.view_count(), a.image_size, a.image_size, 3}, torch::kUInt8);
  const torch::Tensor ego = torch::randn({1, a.ego_dim});
  const torch::Tensor h = torch::randn({batch, a.deter});
  const torch::Tensor z = torch::randn({batch, a.stoch});
  const torch::Tensor action = torch::randn({batch, a.action_dim});
  const torch::Tensor embed_in = torch::randn({1, a.embed});

  const torch::Tensor embed = module->encoder->forward(reference::normalise_views(views), ego);
  const torch::Tensor transition = module->rssm->transition(h, z, action);
  const reference::Gaussian prior = module->rssm->prior(h);
  const reference::Gaussian posterior = module->rssm->posterior(h.slice(0, 0, 1), embed_in);
  const torch::Tensor margin = module->classifier->forward(torch::cat({h, z}, 1));

  // V over the horizon from the first row of h, z with its action held.
  torch::Tensor rollout_h = h.slice(0, 0, 1), rollout_z = z.slice(0, 0, 1);
  const torch::Tensor held = action.slice(0, 0, 1);
  torch::Tensor sum = module->classifier->forward(torch::cat({rollout_h, rollout_z}, 1));
  double discount = 1.0, weights = 1.0;
  for (int step = 0; step < test::kGoldenHorizon; ++step) {
    rollout_h = module->rssm->transition(rollout_h, rollout_z, held);
    rollout_z = module->rssm->prior(rollout_h).mean;
    discount *= metadata.gamma;
    weights += discount;
    sum = sum + discount * module->classifier->forward(torch::cat({rollout_h, rollout_z}, 1));
  }
  const torch::Tensor value = sum / weights;

  const std::vector<Named> named = {{"input.views", views.to(torch::kFloat32)},
                                    {"input.ego", ego},
                                    {"input.h", h},
                                    {"input.z", z},
                                    {"input.action", action},
                                    {"input.embed", embed_in},
                                    {"expected.embed", embed},
                                    {"expected.transition", transition},
                                    {"expected.prior_mean", prior.mean},
                                    {"expected.prior_std", prior.std},
                                    {"expected.posterior_mean", posterior.mean},
                                    {"expected.posterior_std", posterior.std},
                                    {"expected.margin", margin},
                                    {"expected.value", value}};
  std::vector<torch::Tensor> keep;
  std::vector<models::Float32Tensor> tensors;
  for (const Named& entry : named) {
    keep.push_back(entry.tensor.contiguous());
    const torch::Tensor& t = keep.back();
    tensors.push_back({entry.name,
                       std::vector<std::int64_t>(t.sizes().begin(), t.sizes().end()),
                       {t.data_ptr<float>(), static_cast<std::size_t>(t.numel())}});
  }
  models::write_file_atomically(directory + "/" + test::kGoldenTensorsFile,
                                models::serialise_safetensors({{"source", "libtorch " TORCH_VERSION}}, tensors));
  std::printf("wrote %s/%s and %s\n", directory.c_str(), test::kGoldenModelFile, test::kGoldenTensorsFile);
  return 0;
}
