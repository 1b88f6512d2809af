// The lsre model file (docs/architecture.md section 5): a safetensors file whose tensors
// are exactly the architecture's (names, float32, shapes) and whose
// __metadata__ holds the ModelMetadata JSON under "lsre". Loading checks all
// of it and refuses the file with a message naming the tensor or key.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "lsre/models/model_metadata.hpp"

namespace lsre::models {

struct SafetensorsFile;

struct Tensor {
  std::vector<std::int64_t> shape;
  std::vector<float> values;
};

struct Model {
  ModelMetadata metadata;
  std::map<std::string, Tensor> tensors;

  /// The tensor called `name`; throws ModelFileError when there is none.
  [[nodiscard]] const Tensor& tensor(const std::string& name) const;
};

/// Checks `file` against its metadata and builds the model. `source` names the
/// file in errors. Throws ModelFileError.
Model model_from_safetensors(const SafetensorsFile& file, const std::string& source);

/// Reads and checks a model file. Throws ModelFileError.
Model load_model(const std::string& path);

/// Writes `model` (tensors in architecture order). Throws ModelFileError.
void save_model(const std::string& path, const Model& model);

/// A model with random weights, uniform in +-1/sqrt(fan-in) as libtorch
/// initialises layers (LayerNorm: weight 1, bias 0). Same seed, same model.
Model random_model(const ModelMetadata& metadata, std::uint64_t seed);

/// "[16, 3, 4, 4]"
std::string shape_to_string(const std::vector<std::int64_t>& shape);

}  // namespace lsre::models
