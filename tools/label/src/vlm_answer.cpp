// Reading chat-completions answers (see vlm_answer.hpp).
#include "lsre/label/vlm_answer.hpp"

#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>

namespace lsre::label {
namespace {

using nlohmann::json;

ChatAnswer rejected(std::string problem, std::string content = {}) {
  ChatAnswer answer;
  answer.problem = std::move(problem);
  answer.content = std::move(content);
  return answer;
}

// No request of ours comes near a billion tokens; a count beyond is not one.
constexpr std::uint64_t kMostTokens = 1'000'000'000;
// Answers are a few levels deep; deeper text is refused while it is parsed.
constexpr int kDeepestNesting = 32;

/// `text` as JSON, or a discarded value when it is not JSON or nests too deep.
json parse_json(const std::string& text) {
  bool too_deep = false;
  const auto limit_depth = [&too_deep](int depth, json::parse_event_t, json&) {
    too_deep = too_deep || depth > kDeepestNesting;
    return !too_deep;  // false drops the value: the parser stops building deeper
  };
  json value = json::parse(text, limit_depth, false);
  return too_deep ? json(json::value_t::discarded) : value;
}

/// The token counts of `body`'s usage; `problem` says which count is not one.
TokenUsage usage_of(const json& body, std::string& problem) {
  TokenUsage usage;
  const auto usage_field = body.find("usage");
  if (usage_field == body.end() || !usage_field->is_object()) return usage;
  const auto read = [&](const char* key, long& into) {
    const auto value = usage_field->find(key);
    if (value == usage_field->end() || value->is_null()) return;
    if (!value->is_number_unsigned() || value->get<std::uint64_t>() > kMostTokens) {
      if (problem.empty()) problem = "usage." + std::string(key) + " is not a token count (" + value->dump() + ")";
      return;
    }
    into = static_cast<long>(value->get<std::uint64_t>());
  };
  read("prompt_tokens", usage.prompt);
  read("completion_tokens", usage.completion);
  read("total_tokens", usage.total);
  if (usage.total == 0) usage.total = usage.prompt + usage.completion;
  return usage;
}

}  // namespace

ChatAnswer parse_answer_content(const std::string& content) {
  const json answer = parse_json(content);
  if (answer.is_discarded()) return rejected("the content is not JSON (or nests too deep)", content);
  if (!answer.is_object()) return rejected("the content is not a JSON object", content);
  static const std::set<std::string> kKeys = {"unsafe", "confidence", "rule", "reason"};
  for (const auto& [key, value] : answer.items()) {
    if (kKeys.count(key) == 0) return rejected("unexpected key \"" + key + "\"", content);
  }
  for (const std::string& key : kKeys) {
    if (!answer.contains(key)) return rejected("the key \"" + key + "\" is missing", content);
  }
  if (!answer["unsafe"].is_boolean()) return rejected("\"unsafe\" is not true or false", content);
  if (!answer["confidence"].is_number()) return rejected("\"confidence\" is not a number", content);
  if (!answer["rule"].is_string()) return rejected("\"rule\" is not a string", content);
  if (!answer["reason"].is_string()) return rejected("\"reason\" is not a string", content);
  const double confidence = answer["confidence"].get<double>();
  if (!(confidence >= 0.0 && confidence <= 1.0)) return rejected("\"confidence\" is outside 0..1", content);
  TeacherJudgement judgement{answer["unsafe"].get<bool>(), static_cast<float>(confidence),
                             answer["rule"].get<std::string>(), answer["reason"].get<std::string>()};
  static const std::set<std::string> kRules = {"emergency_vehicle", "school_bus", "construction_zone"};
  if (judgement.rule != "none" && kRules.count(judgement.rule) == 0) {
    return rejected(
        "\"rule\" is \"" + judgement.rule + "\", expected emergency_vehicle, school_bus, construction_zone or none",
        content);
  }
  if (judgement.unsafe == (judgement.rule == "none")) {
    return rejected(
        judgement.unsafe ? "\"unsafe\" is true but \"rule\" is none" : "\"unsafe\" is false but \"rule\" names a rule",
        content);
  }
  ChatAnswer accepted;
  accepted.judgement = std::move(judgement);
  accepted.content = content;
  return accepted;
}

ChatAnswer parse_chat_completion(const std::string& body) {
  const json response = parse_json(body);
  if (response.is_discarded() || !response.is_object()) return rejected("the response is not a JSON object");
  std::string usage_problem;
  const TokenUsage usage = usage_of(response, usage_problem);
  if (!usage_problem.empty()) return rejected(usage_problem);
  const auto with_usage = [&](ChatAnswer answer) {
    answer.usage = usage;
    return answer;
  };
  const auto choices = response.find("choices");
  if (choices == response.end() || !choices->is_array() || choices->empty()) {
    return with_usage(rejected("the response has no choices"));
  }
  const json& choice = choices->front();
  const auto message = choice.is_object() ? choice.find("message") : choice.end();
  if (!choice.is_object() || message == choice.end() || !message->is_object()) {
    return with_usage(rejected("the first choice has no message"));
  }
  const auto refusal = message->find("refusal");
  if (refusal != message->end() && refusal->is_string() && !refusal->get<std::string>().empty()) {
    return with_usage(rejected("the model refused: " + refusal->get<std::string>()));
  }
  const auto content = message->find("content");
  const std::string text = content != message->end() && content->is_string() ? content->get<std::string>() : "";
  const auto finish = choice.find("finish_reason");
  if (finish != choice.end() && finish->is_string()) {
    const std::string reason = finish->get<std::string>();
    if (reason == "length") {
      return with_usage(rejected("the answer was truncated (finish_reason length; raise max_tokens?)", text));
    }
    if (reason == "content_filter") return with_usage(rejected("the answer was withheld (content_filter)", text));
  }
  if (text.empty()) return with_usage(rejected("the message has no text content"));
  return with_usage(parse_answer_content(text));
}

}  // namespace lsre::label
