// The safetensors format (see safetensors.hpp).
#include "lsre/models/safetensors.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "lsre/models/model_file_error.hpp"

namespace lsre::models {
namespace {

// A header is tensors with their dtype, shape and offsets, and metadata: a
// few levels; a far deeper one is refused while it is parsed.
constexpr int kDeepestHeaderNesting = 32;

static_assert(std::endian::native == std::endian::little, "safetensors data is little-endian");

using nlohmann::json;

constexpr std::size_t kHeaderLengthBytes = 8;
constexpr std::uint64_t kMaxHeaderBytes = 100 * 1024 * 1024;

std::size_t dtype_size(const std::string& dtype) {
  static const std::map<std::string, std::size_t> sizes = {
      {"BOOL", 1}, {"U8", 1},  {"I8", 1},  {"F8_E5M2", 1}, {"F8_E4M3", 1}, {"I16", 2}, {"U16", 2}, {"F16", 2},
      {"BF16", 2}, {"I32", 4}, {"U32", 4}, {"F32", 4},     {"F64", 8},     {"I64", 8}, {"U64", 8}};
  const auto found = sizes.find(dtype);
  return found == sizes.end() ? 0 : found->second;
}

SafetensorsEntry parse_entry(const json& node, const std::string& where) {
  if (!node.is_object()) throw ModelFileError(where + ": must be an object");
  SafetensorsEntry entry;
  const auto dtype = node.find("dtype");
  if (dtype == node.end() || !dtype->is_string()) throw ModelFileError(where + ": has no dtype string");
  entry.dtype = dtype->get<std::string>();
  const std::size_t element_size = dtype_size(entry.dtype);
  if (element_size == 0) throw ModelFileError(where + ": unknown dtype \"" + entry.dtype + "\"");

  const auto shape = node.find("shape");
  if (shape == node.end() || !shape->is_array()) throw ModelFileError(where + ": has no shape list");
  std::uint64_t elements = 1;
  for (const json& dimension : *shape) {
    if (!dimension.is_number_unsigned()) throw ModelFileError(where + ": shape holds a non-integer or negative size");
    const auto size = dimension.get<std::uint64_t>();
    if (size != 0 && elements > (std::uint64_t{1} << 40) / size) throw ModelFileError(where + ": shape is too large");
    elements *= size;
    entry.shape.push_back(static_cast<std::int64_t>(size));
  }

  const auto offsets = node.find("data_offsets");
  if (offsets == node.end() || !offsets->is_array() || offsets->size() != 2 || !(*offsets)[0].is_number_unsigned() ||
      !(*offsets)[1].is_number_unsigned()) {
    throw ModelFileError(where + ": data_offsets must be two non-negative integers");
  }
  entry.begin = (*offsets)[0].get<std::size_t>();
  entry.end = (*offsets)[1].get<std::size_t>();
  if (entry.end < entry.begin) throw ModelFileError(where + ": data_offsets end before they begin");
  if (entry.end - entry.begin != elements * element_size) {
    throw ModelFileError(where + ": data_offsets span " + std::to_string(entry.end - entry.begin) +
                         " bytes, its shape and dtype need " + std::to_string(elements * element_size));
  }
  return entry;
}

/// The byte ranges must tile [0, data size) exactly: no gap, no overlap.
void check_tiling(const SafetensorsFile& file, const std::string& source) {
  std::vector<std::pair<std::size_t, std::string>> starts;
  for (const auto& [name, entry] : file.tensors) starts.emplace_back(entry.begin, name);
  std::sort(starts.begin(), starts.end());
  std::size_t expected = 0;
  for (const auto& [begin, name] : starts) {
    const SafetensorsEntry& entry = file.tensors.at(name);
    if (begin != expected) {
      throw ModelFileError(source + ": tensor '" + name + "' starts at byte " + std::to_string(begin) + ", expected " +
                           std::to_string(expected) +
                           (begin < expected ? " (overlaps the previous tensor)" : " (gap)"));
    }
    expected = entry.end;
  }
  if (expected != file.data.size()) {
    throw ModelFileError(source + ": the tensors cover " + std::to_string(expected) + " bytes, the file holds " +
                         std::to_string(file.data.size()) + " after its header (truncated or padded)");
  }
}

}  // namespace

SafetensorsFile parse_safetensors(std::span<const std::byte> bytes, const std::string& source) {
  if (bytes.size() < kHeaderLengthBytes) {
    throw ModelFileError(source + ": " + std::to_string(bytes.size()) + " bytes is too short for a safetensors file");
  }
  std::uint64_t header_length = 0;
  std::memcpy(&header_length, bytes.data(), kHeaderLengthBytes);
  if (header_length > kMaxHeaderBytes || header_length > bytes.size() - kHeaderLengthBytes) {
    throw ModelFileError(source + ": header length " + std::to_string(header_length) + " does not fit the file of " +
                         std::to_string(bytes.size()) + " bytes (truncated, or not a safetensors file)");
  }
  const auto* header_begin = reinterpret_cast<const char*>(bytes.data() + kHeaderLengthBytes);
  // JSON text holds no NUL, and the format pads with spaces; a NUL would end
  // the text for some readers and not for others.
  if (const void* nul = std::memchr(header_begin, '\0', header_length); nul != nullptr) {
    throw ModelFileError(source + ": header holds a NUL byte at offset " +
                         std::to_string(kHeaderLengthBytes + (static_cast<const char*>(nul) - header_begin)));
  }
  json header;
  std::set<std::string> top_level_keys;
  std::string duplicate;
  // JSON lets a later key silently replace an earlier one; a tensor defined
  // twice must be refused instead.
  const json::parser_callback_t note_duplicates = [&](int depth, json::parse_event_t event, json& parsed) {
    if (depth > kDeepestHeaderNesting) {
      throw ModelFileError(source + ": header nests deeper than " + std::to_string(kDeepestHeaderNesting) + " levels");
    }
    if (depth == 1 && event == json::parse_event_t::key && !top_level_keys.insert(parsed.get<std::string>()).second) {
      duplicate = parsed.get<std::string>();
    }
    return true;
  };
  try {
    header = json::parse(header_begin, header_begin + header_length, note_duplicates);
  } catch (const json::exception& error) {  // parse errors, and numbers beyond a double (out_of_range)
    throw ModelFileError(source + ": header is not valid JSON: " + error.what());
  }
  if (!duplicate.empty()) throw ModelFileError(source + ": header defines '" + duplicate + "' twice");
  if (!header.is_object()) throw ModelFileError(source + ": header must be a JSON object");

  SafetensorsFile file;
  for (const auto& [name, node] : header.items()) {
    if (name == "__metadata__") {
      if (!node.is_object()) throw ModelFileError(source + ": __metadata__ must be an object");
      for (const auto& [key, value] : node.items()) {
        if (!value.is_string()) throw ModelFileError(source + ": __metadata__." + key + " must be a string");
        file.metadata[key] = value.get<std::string>();
      }
      continue;
    }
    file.tensors[name] = parse_entry(node, source + ": tensor '" + name + "'");
  }
  const std::span<const std::byte> data = bytes.subspan(kHeaderLengthBytes + header_length);
  file.data.assign(data.begin(), data.end());
  check_tiling(file, source);
  return file;
}

SafetensorsFile read_safetensors(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw ModelFileError(path + ": not a regular file" + (error ? ": " + error.message() : std::string()));
  }
  std::ifstream stream(path, std::ios::binary);
  if (!stream) throw ModelFileError(path + ": cannot open: " + std::strerror(errno));
  std::vector<std::byte> bytes;
  stream.seekg(0, std::ios::end);
  const std::streamoff size = stream.tellg();
  constexpr std::streamoff kMaxFileBytes = std::streamoff{4} << 30;  // 4 GiB: far above any lsre model
  if (size < 0 || size > kMaxFileBytes) throw ModelFileError(path + ": cannot size the file, or it exceeds 4 GiB");
  bytes.resize(static_cast<std::size_t>(size));
  stream.seekg(0);
  stream.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!stream) throw ModelFileError(path + ": read failed");
  return parse_safetensors(bytes, path);
}

std::vector<std::byte> serialise_safetensors(const std::map<std::string, std::string>& metadata,
                                             const std::vector<Float32Tensor>& tensors) {
  json header = json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  std::size_t offset = 0;
  for (const Float32Tensor& tensor : tensors) {
    const std::size_t bytes = tensor.values.size() * sizeof(float);
    header[tensor.name] = {{"dtype", "F32"}, {"shape", tensor.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');  // the format pads the header to 8 bytes with spaces
  const std::uint64_t header_length = text.size();

  std::vector<std::byte> out(kHeaderLengthBytes + text.size() + offset);
  std::memcpy(out.data(), &header_length, kHeaderLengthBytes);
  std::memcpy(out.data() + kHeaderLengthBytes, text.data(), text.size());
  std::byte* cursor = out.data() + kHeaderLengthBytes + text.size();
  for (const Float32Tensor& tensor : tensors) {
    std::memcpy(cursor, tensor.values.data(), tensor.values.size() * sizeof(float));
    cursor += tensor.values.size() * sizeof(float);
  }
  return out;
}

void write_file_atomically(const std::string& path, std::span<const std::byte> bytes) {
  const std::string temporary = path + ".partial";
  {
    std::ofstream stream(temporary, std::ios::binary | std::ios::trunc);
    if (!stream) throw ModelFileError(temporary + ": cannot create: " + std::strerror(errno));
    stream.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!stream.flush()) throw ModelFileError(temporary + ": write failed");
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) throw ModelFileError(path + ": cannot rename " + temporary + ": " + error.message());
}

}  // namespace lsre::models
