// The prompt template (see prompt_template.hpp).
#include "lsre/label/prompt_template.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace lsre::label {
namespace {

constexpr std::array<std::string_view, 5> kPlaceholders = {"time_s", "views", "ego_state", "ego_motion",
                                                           "previous_judgement"};

int line_of(const std::string& text, std::size_t offset) {
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(offset), '\n'));
}

/// Calls `visit(name, begin, end)` for each {{name}}; throws on an unclosed one.
template <typename Visit>
void for_each_placeholder(const std::string& text, const std::string& where, int first_line, Visit visit) {
  std::size_t at = 0;
  while ((at = text.find("{{", at)) != std::string::npos) {
    const std::size_t close = text.find("}}", at);
    if (close == std::string::npos) {
      throw std::runtime_error(where + ":" + std::to_string(first_line + line_of(text, at) - 1) +
                               ": a placeholder opened with {{ is not closed");
    }
    visit(text.substr(at + 2, close - at - 2), at, close + 2);
    at = close + 2;
  }
}

std::string trimmed(const std::string& text) {
  const auto begin = text.find_first_not_of(" \n\r\t");
  if (begin == std::string::npos) return {};
  const auto end = text.find_last_not_of(" \n\r\t");
  return text.substr(begin, end - begin + 1);
}

}  // namespace

PromptTemplate parse_prompt_template(const std::string& text, const std::string& file) {
  const std::size_t marker = text.find(kFrameMessageMarker);
  if (marker == std::string::npos) {
    throw std::runtime_error(file + ": no line \"" + std::string(kFrameMessageMarker) +
                             "\" between the system message and the frame message");
  }
  PromptTemplate prompt;
  prompt.file = file;
  prompt.system = trimmed(text.substr(0, marker));
  const std::size_t frame_begin = marker + std::string_view(kFrameMessageMarker).size();
  prompt.frame = trimmed(text.substr(frame_begin));
  if (prompt.system.empty()) throw std::runtime_error(file + ": the system message (before the marker) is empty");
  if (prompt.frame.empty()) throw std::runtime_error(file + ": the frame message (after the marker) is empty");
  const int frame_line = line_of(text, text.find_first_not_of(" \n\r\t", frame_begin));
  for_each_placeholder(prompt.frame, file, frame_line, [&](const std::string& name, std::size_t at, std::size_t) {
    if (std::find(kPlaceholders.begin(), kPlaceholders.end(), name) == kPlaceholders.end()) {
      throw std::runtime_error(file + ":" + std::to_string(frame_line + line_of(prompt.frame, at) - 1) +
                               ": unknown placeholder {{" + name +
                               "}} (known: time_s, views, ego_state, ego_motion, previous_judgement)");
    }
  });
  if (prompt.system.find("{{") != std::string::npos) {
    throw std::runtime_error(file + ":" + std::to_string(line_of(text, text.find("{{"))) +
                             ": placeholders belong in the frame message, after the marker");
  }
  return prompt;
}

PromptTemplate load_prompt_template(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error(path + ": cannot read the prompt template");
  std::stringstream text;
  text << file.rdbuf();
  return parse_prompt_template(text.str(), path);
}

std::string render_frame_message(const PromptTemplate& prompt, const std::map<std::string, std::string>& values) {
  std::string out;
  std::size_t copied = 0;
  for_each_placeholder(prompt.frame, prompt.file, 1, [&](const std::string& name, std::size_t at, std::size_t end) {
    const auto value = values.find(name);
    if (value == values.end()) throw std::logic_error("render_frame_message: no value for {{" + name + "}}");
    out += prompt.frame.substr(copied, at - copied);
    out += value->second;
    copied = end;
  });
  return out + prompt.frame.substr(copied);
}

}  // namespace lsre::label
