// known_value_model: see the header.
#include "known_value_model.hpp"

#include <algorithm>
#include <string>

namespace lsre::test {

models::Model known_value_model(float posterior_z0, float prior_z0) {
  models::Model model =
      models::random_model(models::ModelMetadata::with_identity_normalisation(models::ModelArchitecture{}), 3);
  const models::ModelArchitecture& a = model.metadata.architecture;
  const auto zeroed = [&](const std::string& name) {
    models::Tensor& tensor = model.tensors.at(name);
    std::fill(tensor.values.begin(), tensor.values.end(), 0.0F);
    return &tensor.values;
  };
  zeroed("rssm.posterior_out.weight");
  (*zeroed("rssm.posterior_out.bias"))[0] = posterior_z0;
  zeroed("rssm.prior_out.weight");
  (*zeroed("rssm.prior_out.bias"))[0] = prior_z0;
  const std::size_t layers = a.classifier_hidden.size() + 1;
  for (std::size_t layer = 1; layer <= layers; ++layer) {
    const std::string name = "classifier.layer" + std::to_string(layer);
    // Unit 0 carries z0: column `deter` of the first layer's input [h, z], column 0 after it.
    (*zeroed(name + ".weight"))[layer == 1 ? static_cast<std::size_t>(a.deter) : 0] = 1.0F;
    (*zeroed(name + ".bias"))[0] = layer == 1 ? 10.0F : layer == layers ? -10.0F : 0.0F;
  }
  return model;
}

double known_value(float margin_now, float prior_margin, int horizon, double gamma) {
  double sum = margin_now, weights = 1.0, discount = 1.0;
  for (int k = 1; k <= horizon; ++k) {
    discount *= gamma;
    sum += discount * prior_margin;
    weights += discount;
  }
  return sum / weights;
}

}  // namespace lsre::test
