// Reading a JSON file of a dataset (meta.json, splits.json, teacher.json, an
// eval shard's tally.json): a missing, oversized or too deeply nested file,
// a syntax error and a number out of range are each an error naming the file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <system_error>

namespace lsre::dataset {

/// The largest dataset JSON file read (a tally of thousands of clips is a few MiB).
inline constexpr std::uintmax_t kLargestJsonBytes = 64 << 20;
/// The deepest nesting read: ours go four levels deep; a deeper file is
/// refused while it is parsed, before it can exhaust the stack.
inline constexpr int kDeepestJsonNesting = 32;

/// `missing_hint` is appended to the "cannot open" error, e.g. "(a dataset needs splits.json)".
inline nlohmann::json read_json_file(const std::string& path, const std::string& missing_hint = "") {
  std::ifstream stream(path);
  if (!stream) throw std::runtime_error(path + ": cannot open" + (missing_hint.empty() ? "" : " " + missing_hint));
  std::error_code size_error;
  const std::uintmax_t size = std::filesystem::file_size(path, size_error);
  if (!size_error && size > kLargestJsonBytes) {
    throw std::runtime_error(path + ": " + std::to_string(size) + " bytes; a dataset JSON file is at most " +
                             std::to_string(kLargestJsonBytes));
  }
  const auto limit_depth = [&path](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
    if (depth > kDeepestJsonNesting) {
      throw std::runtime_error(path + ": nested deeper than " + std::to_string(kDeepestJsonNesting) + " levels");
    }
    return true;
  };
  try {
    return nlohmann::json::parse(stream, limit_depth);
  } catch (const nlohmann::json::exception& error) {  // syntax errors, and numbers out of range (1e400)
    throw std::runtime_error(path + ": not JSON (" + error.what() + ")");
  }
}

}  // namespace lsre::dataset
