// Reading a chat-completions response strictly: the envelope (choices,
// message, finish_reason, refusal, usage) and the answer in its content,
// which must be exactly {"unsafe", "confidence", "rule", "reason"} with the
// right types, a confidence in [0, 1], a known rule, and a rule that agrees
// with `unsafe`. Anything else is a problem in words, never a guess.
#pragma once

#include <optional>
#include <string>

#include "lsre/label/teacher_judgement.hpp"

namespace lsre::label {

/// The API's usage field; zeros where the server gives none.
struct TokenUsage {
  long prompt = 0;
  long completion = 0;
  long total = 0;
};

struct ChatAnswer {
  std::optional<TeacherJudgement> judgement;  ///< empty when the answer cannot be used
  std::string problem;                        ///< why there is no judgement: "the content is not JSON", ...
  std::string content;                        ///< the assistant's text, for the reminder
  TokenUsage usage;
};

/// Parses a 200 response body.
[[nodiscard]] ChatAnswer parse_chat_completion(const std::string& body);

/// Checks the answer object itself (the content of the message).
[[nodiscard]] ChatAnswer parse_answer_content(const std::string& content);

}  // namespace lsre::label
