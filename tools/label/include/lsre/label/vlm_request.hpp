// One chat-completions request per key frame t (paper section IV.B): the four
// views as JPEG data URLs, the ego state s_t, the ego motion since the
// previous key frame Δs = s_t − s_{t−}, the previous key frame's judgement
// ŷ_{t−}, and the prompt; the answer is asked for as a strict JSON schema.
// Serialised deterministically, so the same key frame gives the same bytes and
// the answer cache recognises it.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "lsre/dataset/clip.hpp"
#include "lsre/label/prompt_template.hpp"
#include "lsre/label/teacher_judgement.hpp"
#include "lsre/label/vlm_config.hpp"

namespace lsre::label {

/// What the text of a key frame's request says besides the images.
struct KeyFrameFacts {
  int frame = 0;
  double time_s = 0.0;
  std::array<float, 4> ego{};  ///< s_t: speed m/s, acceleration m/s², yaw rate rad/s, steering rad
  /// Δs = s_t − s_{t−} and the time between; empty at the clip's first key frame.
  std::optional<std::array<float, 4>> ego_change;
  double since_previous_s = 0.0;
  /// ŷ_{t−}: empty at the first key frame, and when the previous key frame's labelling failed.
  std::optional<TeacherJudgement> previous;
  bool previous_failed = false;
  std::vector<std::string> views;  ///< camera names, in the order of the images
};

/// The facts of key frame `keys[index]` of a clip; `previous` is the judgement
/// of `keys[index - 1]` (empty when it failed).
[[nodiscard]] KeyFrameFacts key_frame_facts(const dataset::ClipMeta& clip, const std::vector<dataset::EgoSample>& ego,
                                            const std::vector<int>& keys, std::size_t index,
                                            const std::optional<TeacherJudgement>& previous);

/// The frame message: the template's frame part filled with `facts`.
[[nodiscard]] std::string frame_message(const PromptTemplate& prompt, const KeyFrameFacts& facts);

/// The JSON schema of an answer: {"unsafe", "confidence", "rule", "reason"}, nothing else.
[[nodiscard]] nlohmann::json answer_schema();

/// The request body; `jpeg_views[i]` is the JPEG of facts.views[i].
[[nodiscard]] nlohmann::json chat_request(const VlmConfig& config, const PromptTemplate& prompt,
                                          const KeyFrameFacts& facts, const std::vector<std::string>& jpeg_views);

/// Appends the rejected answer (when there was text) and a user message that
/// names `problem` and asks again for the JSON object alone.
void append_format_reminder(nlohmann::json& request, const std::string& rejected_content, const std::string& problem);

}  // namespace lsre::label
