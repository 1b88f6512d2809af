// Reading and writing the safetensors format (an 8-byte little-endian header
// length, a JSON header, then the raw tensor bytes), with the format's own
// rules checked: a header that fits the file, known dtypes, byte ranges that
// match their shapes and tile the data exactly, string-only metadata.
// Nothing lsre-specific lives here; model_file.hpp adds that.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace lsre::models {

struct SafetensorsEntry {
  std::string dtype;  ///< "F32", "F16", "I64", ...
  std::vector<std::int64_t> shape;
  std::size_t begin = 0;  ///< byte range in SafetensorsFile::data
  std::size_t end = 0;
};

struct SafetensorsFile {
  std::map<std::string, std::string> metadata;
  std::map<std::string, SafetensorsEntry> tensors;
  std::vector<std::byte> data;
};

/// Parses `bytes` (a whole file); `source` names it in errors. Throws ModelFileError.
SafetensorsFile parse_safetensors(std::span<const std::byte> bytes, const std::string& source);

/// Reads and parses the file at `path`. Throws ModelFileError.
SafetensorsFile read_safetensors(const std::string& path);

/// One float32 tensor to write.
struct Float32Tensor {
  std::string name;
  std::vector<std::int64_t> shape;
  std::span<const float> values;
};

/// The bytes of a safetensors file holding `tensors` (in the order given) and `metadata`.
std::vector<std::byte> serialise_safetensors(const std::map<std::string, std::string>& metadata,
                                             const std::vector<Float32Tensor>& tensors);

/// Writes `bytes` to `path` through a temporary file and a rename, so a
/// reader never sees half a model. Throws ModelFileError.
void write_file_atomically(const std::string& path, std::span<const std::byte> bytes);

}  // namespace lsre::models
