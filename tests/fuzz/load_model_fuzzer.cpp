// A model file as lsred loads it (load_model: the safetensors container, the
// metadata JSON, the architecture's tensors by name, dtype, shape and
// finiteness): refused with ModelFileError, or a model that saves and loads
// back to the same metadata and the same weights.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "lsre/models/model_file.hpp"
#include "lsre/models/model_file_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/lsre_fuzz_model_" + std::to_string(getpid()) + ".safetensors";
  static const std::string saved = "/tmp/lsre_fuzz_model_" + std::to_string(getpid()) + ".saved.safetensors";
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  lsre::models::Model model;
  try {
    model = lsre::models::load_model(path);
  } catch (const lsre::models::ModelFileError&) {
    return 0;
  }
  for (const auto& [name, tensor] : model.tensors) {
    std::size_t elements = 1;
    for (std::int64_t extent : tensor.shape) elements *= static_cast<std::size_t>(extent);
    if (elements != tensor.values.size()) std::abort();
    for (float value : tensor.values) {
      if (!std::isfinite(value)) std::abort();
    }
  }
  lsre::models::save_model(saved, model);
  const lsre::models::Model again = lsre::models::load_model(saved);
  if (lsre::models::metadata_to_json(again.metadata) != lsre::models::metadata_to_json(model.metadata)) std::abort();
  if (again.tensors.size() != model.tensors.size()) std::abort();
  for (const auto& [name, tensor] : model.tensors) {
    const lsre::models::Tensor& back = again.tensor(name);
    if (back.shape != tensor.shape || back.values != tensor.values) std::abort();
  }
  return 0;
}
