// Reading a TOML config file (lsred.toml, the [vlm] file) before its tables
// are read: a size limit checked before anything is read into memory, text
// that toml++ 3.3 cannot be trusted with refused by place, and toml++'s own
// parse errors turned into ConfigError with file, line and column.
#pragma once

#include <toml++/toml.h>
#include <cstddef>
#include <string>
#include <string_view>

namespace lsre::config {

/// A config is a page of settings; anything larger is not one.
inline constexpr std::size_t kLargestConfigBytes = 1 << 20;

/// The file's text. Throws ConfigError naming the file when it cannot be
/// read or is larger than kLargestConfigBytes (checked before reading it).
[[nodiscard]] std::string read_config_file(const std::string& path);

/// Parses `text` (named `file` in errors). Throws ConfigError at
/// "file:line:column: problem" for a TOML error, and for a character outside
/// ASCII anywhere but inside a string or a comment: toml++ 3.3 reaches
/// unreachable code on some of them (U+00A1..U+0499) where it expects
/// whitespace, and no key or value of ours needs one there.
[[nodiscard]] toml::table parse_toml_config(std::string_view text, const std::string& file);

}  // namespace lsre::config
