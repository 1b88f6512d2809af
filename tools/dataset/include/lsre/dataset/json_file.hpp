// Reading a JSON file of a dataset (meta.json, splits.json, teacher.json, an
// eval shard's tally.json): a missing file or a syntax error is an error
// naming the file.
#pragma once

#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace lsre::dataset {

/// `missing_hint` is appended to the "cannot open" error, e.g. "(a dataset needs splits.json)".
inline nlohmann::json read_json_file(const std::string& path, const std::string& missing_hint = "") {
  std::ifstream stream(path);
  if (!stream) throw std::runtime_error(path + ": cannot open" + (missing_hint.empty() ? "" : " " + missing_hint));
  try {
    return nlohmann::json::parse(stream);
  } catch (const nlohmann::json::parse_error& error) {
    throw std::runtime_error(path + ": not JSON (" + error.what() + ")");
  }
}

}  // namespace lsre::dataset
