// The VLM prompt template (config/prompts/semantic_risk.md): the system
// message, then a line `<!-- frame message -->`, then the text sent with each
// key frame's images, in which {{time_s}}, {{views}}, {{ego_state}},
// {{ego_motion}} and {{previous_judgement}} are replaced by that frame's facts.
#pragma once

#include <map>
#include <string>

namespace lsre::label {

inline constexpr const char* kFrameMessageMarker = "<!-- frame message -->";

struct PromptTemplate {
  std::string file;
  std::string system;  ///< sent as is
  std::string frame;   ///< with placeholders
};

/// Reads and checks a template. Throws std::runtime_error naming the file (and
/// line) when the marker is missing, a part is empty, or a placeholder is
/// unknown or unclosed.
[[nodiscard]] PromptTemplate load_prompt_template(const std::string& path);
[[nodiscard]] PromptTemplate parse_prompt_template(const std::string& text, const std::string& file);

/// The frame part with every placeholder replaced; `values` must name each of them.
[[nodiscard]] std::string render_frame_message(const PromptTemplate& prompt,
                                               const std::map<std::string, std::string>& values);

}  // namespace lsre::label
