// The lsre model file (see model_file.hpp).
#include "lsre/models/model_file.hpp"

#include <cmath>
#include <cstring>
#include <random>
#include <set>

#include "lsre/models/safetensors.hpp"

namespace lsre::models {
namespace {

constexpr const char* kMetadataKey = "lsre";

std::size_t element_count(const std::vector<std::int64_t>& shape) {
  std::size_t count = 1;
  for (std::int64_t size : shape) count *= static_cast<std::size_t>(size);
  return count;
}

Tensor read_tensor(const SafetensorsFile& file, const TensorSpec& spec, const std::string& source) {
  const auto found = file.tensors.find(spec.name);
  if (found == file.tensors.end()) throw ModelFileError(source + ": tensor '" + spec.name + "' is missing");
  const SafetensorsEntry& entry = found->second;
  if (entry.dtype != "F32") {
    throw ModelFileError(source + ": tensor '" + spec.name + "' has dtype " + entry.dtype + "; lsre models are F32");
  }
  if (entry.shape != spec.shape) {
    throw ModelFileError(source + ": tensor '" + spec.name + "' has shape " + shape_to_string(entry.shape) +
                         ", the architecture in the metadata needs " + shape_to_string(spec.shape));
  }
  Tensor tensor{spec.shape, std::vector<float>(element_count(spec.shape))};
  std::memcpy(tensor.values.data(), file.data.data() + entry.begin, entry.end - entry.begin);
  for (std::size_t i = 0; i < tensor.values.size(); ++i) {
    if (!std::isfinite(tensor.values[i])) {
      throw ModelFileError(source + ": tensor '" + spec.name + "' holds " +
                           (std::isnan(tensor.values[i]) ? "NaN" : "Inf") + " at element " + std::to_string(i));
    }
  }
  return tensor;
}

}  // namespace

const Tensor& Model::tensor(const std::string& name) const {
  const auto found = tensors.find(name);
  if (found == tensors.end()) throw ModelFileError("model has no tensor '" + name + "'");
  return found->second;
}

std::string shape_to_string(const std::vector<std::int64_t>& shape) {
  std::string text = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) text += (i ? ", " : "") + std::to_string(shape[i]);
  return text + "]";
}

Model model_from_safetensors(const SafetensorsFile& file, const std::string& source) {
  const auto metadata = file.metadata.find(kMetadataKey);
  if (metadata == file.metadata.end()) {
    throw ModelFileError(source + ": __metadata__ has no \"" + std::string(kMetadataKey) +
                         "\" entry: not an lsre model file");
  }
  Model model;
  try {
    model.metadata = metadata_from_json(metadata->second);
  } catch (const ModelFileError& error) {
    throw ModelFileError(source + ": " + error.what());
  }
  const std::vector<TensorSpec> specs = inference_tensors(model.metadata.architecture);
  std::set<std::string> expected;
  for (const TensorSpec& spec : specs) {
    model.tensors[spec.name] = read_tensor(file, spec, source);
    expected.insert(spec.name);
  }
  for (const auto& [name, entry] : file.tensors) {
    if (expected.count(name) == 0) {
      throw ModelFileError(source + ": tensor '" + name + "' is not part of the architecture in the metadata");
    }
  }
  return model;
}

Model load_model(const std::string& path) { return model_from_safetensors(read_safetensors(path), path); }

void save_model(const std::string& path, const Model& model) {
  std::vector<Float32Tensor> tensors;
  for (const TensorSpec& spec : inference_tensors(model.metadata.architecture)) {
    const Tensor& tensor = model.tensor(spec.name);
    if (tensor.shape != spec.shape || tensor.values.size() != element_count(spec.shape)) {
      throw ModelFileError(path + ": tensor '" + spec.name + "' has shape " + shape_to_string(tensor.shape) +
                           ", the architecture needs " + shape_to_string(spec.shape));
    }
    tensors.push_back({spec.name, spec.shape, tensor.values});
  }
  write_file_atomically(path, serialise_safetensors({{kMetadataKey, metadata_to_json(model.metadata)}}, tensors));
}

Model random_model(const ModelMetadata& metadata, std::uint64_t seed) {
  Model model;
  model.metadata = metadata;
  std::mt19937_64 random(seed);
  for (const TensorSpec& spec : inference_tensors(metadata.architecture)) {
    Tensor tensor{spec.shape, std::vector<float>(element_count(spec.shape))};
    const bool is_norm = spec.name.find("_norm.") != std::string::npos;
    if (is_norm) {
      const float fill = spec.name.ends_with(".weight") ? 1.0F : 0.0F;
      std::fill(tensor.values.begin(), tensor.values.end(), fill);
    } else {
      // fan-in of the layer the tensor belongs to: its weight's inputs.
      const std::string weight = spec.name.substr(0, spec.name.rfind('.')) + ".weight";
      std::vector<std::int64_t> weight_shape = spec.shape;
      for (const TensorSpec& other : inference_tensors(metadata.architecture)) {
        if (other.name == weight) weight_shape = other.shape;
      }
      const std::size_t fan_in = element_count(weight_shape) / static_cast<std::size_t>(weight_shape[0]);
      const float bound = 1.0F / std::sqrt(static_cast<float>(fan_in));
      std::uniform_real_distribution<float> uniform(-bound, bound);
      for (float& value : tensor.values) value = uniform(random);
    }
    model.tensors[spec.name] = std::move(tensor);
  }
  return model;
}

}  // namespace lsre::models
