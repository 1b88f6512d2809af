// Reading a TOML config file (see toml_config_file.hpp).
#include "lsre/config/toml_config_file.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "lsre/config/config_error.hpp"

namespace lsre::config {
namespace {

std::string place(const std::string& file, int line, int column) {
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

/// Walks the text as TOML's lexer would see strings and comments, and
/// refuses the first byte above 0x7F that is outside both.
void refuse_non_ascii_outside_strings(std::string_view text, const std::string& file) {
  enum class Inside { code, comment, basic, literal, multiline_basic, multiline_literal };
  Inside inside = Inside::code;
  int line = 1;
  int column = 1;
  for (std::size_t i = 0; i < text.size(); ++i, ++column) {
    const char c = text[i];
    const std::string_view rest = text.substr(i);
    if (c == '\n') {
      ++line;
      column = 0;
      if (inside == Inside::comment || inside == Inside::basic || inside == Inside::literal) inside = Inside::code;
      continue;
    }
    switch (inside) {
      case Inside::code:
        if (static_cast<unsigned char>(c) > 0x7F) {
          throw ConfigError(place(file, line, column) +
                            ": a character outside ASCII outside a string or comment (only strings and comments may "
                            "hold one)");
        }
        if (c == '#') inside = Inside::comment;
        if (rest.starts_with("\"\"\"")) {
          inside = Inside::multiline_basic;
          i += 2;
          column += 2;
        } else if (rest.starts_with("'''")) {
          inside = Inside::multiline_literal;
          i += 2;
          column += 2;
        } else if (c == '"') {
          inside = Inside::basic;
        } else if (c == '\'') {
          inside = Inside::literal;
        }
        break;
      case Inside::basic:
      case Inside::multiline_basic:
        if (c == '\\' && i + 1 < text.size()) {  // an escape: the next character cannot end the string
          ++i;
          ++column;
          if (text[i] == '\n') {  // a line-ending backslash of a multi-line string
            ++line;
            column = 0;
          }
        } else if (inside == Inside::multiline_basic ? rest.starts_with("\"\"\"") : c == '"') {
          if (inside == Inside::multiline_basic) {
            i += 2;
            column += 2;
          }
          inside = Inside::code;
        }
        break;
      case Inside::literal:
        if (c == '\'') inside = Inside::code;
        break;
      case Inside::multiline_literal:
        if (rest.starts_with("'''")) {
          i += 2;
          column += 2;
          inside = Inside::code;
        }
        break;
      case Inside::comment:
        break;
    }
  }
}

}  // namespace

std::string read_config_file(const std::string& path) {
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error) throw ConfigError(path + ": cannot read the config file (" + error.message() + ")");
  if (size > kLargestConfigBytes) {
    throw ConfigError(path + ": " + std::to_string(size) + " bytes; a config file is at most " +
                      std::to_string(kLargestConfigBytes) + " bytes");
  }
  std::ifstream stream(path, std::ios::binary);
  if (!stream) throw ConfigError(path + ": cannot open the config file");
  std::ostringstream text;
  text << stream.rdbuf();
  return text.str();
}

toml::table parse_toml_config(std::string_view text, const std::string& file) {
  if (text.size() > kLargestConfigBytes) {
    throw ConfigError(file + ": " + std::to_string(text.size()) + " bytes; a config file is at most " +
                      std::to_string(kLargestConfigBytes) + " bytes");
  }
  refuse_non_ascii_outside_strings(text, file);
  try {
    return toml::parse(text, file);
  } catch (const toml::parse_error& parse_error) {
    const auto& where = parse_error.source().begin;
    throw ConfigError(place(file, static_cast<int>(where.line), static_cast<int>(where.column)) + ": " +
                      std::string(parse_error.description()));
  }
}

}  // namespace lsre::config
