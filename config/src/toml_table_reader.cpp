// TomlTableReader (see toml_table_reader.hpp).
#include "lsre/config/toml_table_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "lsre/config/config_error.hpp"

namespace lsre::config {
namespace {

const toml::table& empty_table() {
  static const toml::table empty;
  return empty;
}

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date or time";
  }
}

std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

}  // namespace

TomlTableReader::TomlTableReader(const toml::table& table, std::string path, std::string file)
    : table_(table), path_(std::move(path)), file_(std::move(file)) {}

bool TomlTableReader::has(const std::string& key) const { return table_.contains(key); }

bool TomlTableReader::is_table(const std::string& key) const {
  const toml::node* node = table_.get(key);
  return node != nullptr && node->is_table();
}

const toml::node* TomlTableReader::find(const std::string& key) {
  read_.insert(key);
  return table_.get(key);
}

std::string TomlTableReader::where(const std::string& key) const {
  const toml::node* node = table_.get(key);
  const toml::source_region& source = node != nullptr ? node->source() : table_.source();
  std::string location = file_;
  if (source.begin.line != 0) {
    // Appended piece by piece: GCC 12 at -O3 misreads ":" + a temporary string as an overlapping copy.
    location += ':';
    location += std::to_string(source.begin.line);
    location += ':';
    location += std::to_string(source.begin.column);
  }
  return location + ": " + (path_.empty() ? key : path_ + "." + key);
}

void TomlTableReader::fail(const std::string& key, const std::string& problem) const {
  throw ConfigError(where(key) + ": " + problem);
}

std::string TomlTableReader::string(const std::string& key, const std::string& fallback) {
  const toml::node* node = find(key);
  if (node == nullptr) return fallback;
  if (!node->is_string()) fail(key, "expected a string, got " + type_name(*node));
  const std::string& value = node->as_string()->get();
  // "\u0000" is legal TOML, but a path or name would end there for every C API.
  if (value.find('\0') != std::string::npos) fail(key, "contains a NUL character (\\u0000)");
  return value;
}

std::string TomlTableReader::required_string(const std::string& key) {
  if (!has(key)) fail(key, "is required (a string)");
  std::string value = string(key, "");
  if (value.empty()) fail(key, "must not be empty");
  return value;
}

std::string TomlTableReader::choice(const std::string& key, const std::vector<std::string>& allowed,
                                    const std::string& fallback) {
  std::string value = string(key, fallback);
  if (std::find(allowed.begin(), allowed.end(), value) == allowed.end()) {
    std::string list;
    for (const std::string& option : allowed) list += (list.empty() ? "\"" : ", \"") + option + "\"";
    fail(key, "expected one of " + list + ", got \"" + value + "\"");
  }
  return value;
}

std::int64_t TomlTableReader::integer(const std::string& key, std::int64_t minimum, std::int64_t maximum,
                                      std::int64_t fallback) {
  const toml::node* node = find(key);
  if (node == nullptr) return fallback;
  if (!node->is_integer()) fail(key, "expected an integer, got " + type_name(*node));
  const std::int64_t value = node->as_integer()->get();
  if (value < minimum || value > maximum) {
    fail(key,
         "must be in " + std::to_string(minimum) + ".." + std::to_string(maximum) + ", got " + std::to_string(value));
  }
  return value;
}

double TomlTableReader::number(const std::string& key, double minimum, double maximum, double fallback) {
  return optional_number(key, minimum, maximum).value_or(fallback);
}

std::optional<double> TomlTableReader::optional_number(const std::string& key, double minimum, double maximum) {
  const toml::node* node = find(key);
  if (node == nullptr) return std::nullopt;
  double value = 0.0;
  if (node->is_integer()) {
    value = static_cast<double>(node->as_integer()->get());
  } else if (node->is_floating_point()) {
    value = node->as_floating_point()->get();
  } else {
    fail(key, "expected a number, got " + type_name(*node));
  }
  if (!std::isfinite(value) || value < minimum || value > maximum) {
    fail(key, "must be in " + format_number(minimum) + ".." + format_number(maximum) + ", got " + format_number(value));
  }
  return value;
}

bool TomlTableReader::boolean(const std::string& key, bool fallback) {
  const toml::node* node = find(key);
  if (node == nullptr) return fallback;
  if (!node->is_boolean()) fail(key, "expected true or false, got " + type_name(*node));
  return node->as_boolean()->get();
}

TomlTableReader TomlTableReader::table(const std::string& key) {
  const toml::node* node = find(key);
  const std::string path = path_.empty() ? key : path_ + "." + key;
  if (node == nullptr) return {empty_table(), path, file_};
  if (!node->is_table()) fail(key, "expected a table, got " + type_name(*node));
  return {*node->as_table(), path, file_};
}

std::vector<std::string> TomlTableReader::keys() const {
  std::vector<std::string> result;
  for (const auto& [key, node] : table_) result.emplace_back(key.str());
  std::sort(result.begin(), result.end(), [this](const std::string& a, const std::string& b) {
    const auto& sa = table_.get(a)->source().begin;
    const auto& sb = table_.get(b)->source().begin;
    return sa.line != sb.line ? sa.line < sb.line : sa.column < sb.column;
  });
  return result;
}

void TomlTableReader::finish() const {
  for (const std::string& key : keys()) {
    if (read_.count(key) == 0) fail(key, "unknown key");
  }
}

}  // namespace lsre::config
