// TomlTableReader: reads one TOML table of a config strictly (lsred.toml,
// and the [vlm] section `lsre label` reads): each value is fetched with its
// type and range, every key that was never asked for is an error (a typo must
// not be silently ignored), and every error names the file, line, column and
// the key's full path.
#pragma once

#include <toml++/toml.h>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace lsre::config {

class TomlTableReader {
 public:
  /// `path` is the table's dotted name ("" for the root), `file` the config's name in errors.
  TomlTableReader(const toml::table& table, std::string path, std::string file);

  [[nodiscard]] bool has(const std::string& key) const;
  /// Whether `key` holds a table (for entries that are a value or a table of options).
  [[nodiscard]] bool is_table(const std::string& key) const;
  [[nodiscard]] std::string string(const std::string& key, const std::string& fallback);
  [[nodiscard]] std::string required_string(const std::string& key);
  [[nodiscard]] std::string choice(const std::string& key, const std::vector<std::string>& allowed,
                                   const std::string& fallback);
  [[nodiscard]] std::int64_t integer(const std::string& key, std::int64_t minimum, std::int64_t maximum,
                                     std::int64_t fallback);
  [[nodiscard]] double number(const std::string& key, double minimum, double maximum, double fallback);
  [[nodiscard]] std::optional<double> optional_number(const std::string& key, double minimum, double maximum);
  [[nodiscard]] bool boolean(const std::string& key, bool fallback);
  /// A sub-table; an empty one when the key is absent.
  [[nodiscard]] TomlTableReader table(const std::string& key);
  /// The keys of this table, in file order (for tables of named entries such as cameras).
  [[nodiscard]] std::vector<std::string> keys() const;

  /// Throws ConfigError for the first key that nothing read.
  void finish() const;

  [[nodiscard]] std::string where(const std::string& key) const;  ///< "file:line:column: path.key"
  [[nodiscard]] const std::string& file() const noexcept { return file_; }

 private:
  const toml::node* find(const std::string& key);
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;

  const toml::table& table_;
  std::string path_;
  std::string file_;
  std::set<std::string> read_;
};

}  // namespace lsre::config
