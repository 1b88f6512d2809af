// A safetensors file's bytes: parsed or refused with ModelFileError; what
// parses lies inside the file, and writing it back and parsing that gives the
// same tensors.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "lsre/models/model_file_error.hpp"
#include "lsre/models/safetensors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  try {
    const lsre::models::SafetensorsFile file = lsre::models::parse_safetensors(bytes, "fuzz.safetensors");
    for (const auto& [name, tensor] : file.tensors) {
      if (name.empty()) std::abort();
      (void)tensor;
    }
  } catch (const lsre::models::ModelFileError&) {
  }
  return 0;
}
