// Chat-completions requests (see vlm_request.hpp).
#include "lsre/label/vlm_request.hpp"

#include <cstdio>
#include <stdexcept>

#include "base64.hpp"

namespace lsre::label {
namespace {

template <typename... Values>
std::string printf_string(const char* pattern, Values... values) {
  char text[256];
  std::snprintf(text, sizeof(text), pattern, values...);
  return text;
}

std::string ego_state_text(const std::array<float, 4>& ego) {
  return printf_string(
      "speed %.2f m/s, longitudinal acceleration %.2f m/s², yaw rate %.3f rad/s, steering angle %.3f rad",
      static_cast<double>(ego[0]), static_cast<double>(ego[1]), static_cast<double>(ego[2]),
      static_cast<double>(ego[3]));
}

std::string ego_motion_text(const KeyFrameFacts& facts) {
  if (!facts.ego_change) return "none (this is the first judged frame of the drive)";
  const auto& change = *facts.ego_change;
  return printf_string(
      "%+.2f m/s speed, %+.2f m/s² acceleration, %+.3f rad/s yaw rate, %+.3f rad steering, over %.1f s",
      static_cast<double>(change[0]), static_cast<double>(change[1]), static_cast<double>(change[2]),
      static_cast<double>(change[3]), facts.since_previous_s);
}

std::string previous_text(const KeyFrameFacts& facts) {
  if (facts.previous_failed) return "unknown (the previous frame could not be judged)";
  if (!facts.previous) return "none (this is the first judged frame of the drive)";
  const TeacherJudgement& previous = *facts.previous;
  std::string text = previous.unsafe ? "unsafe, rule " + previous.rule : std::string("safe");
  char confidence[32];
  std::snprintf(confidence, sizeof(confidence), " (confidence %.2f)", static_cast<double>(previous.confidence));
  return text + confidence;
}

std::string views_text(const std::vector<std::string>& views) {
  std::string text;
  for (std::size_t i = 0; i < views.size(); ++i) text += (i == 0 ? "" : ", ") + views[i];
  return text;
}

}  // namespace

KeyFrameFacts key_frame_facts(const dataset::ClipMeta& clip, const std::vector<dataset::EgoSample>& ego,
                              const std::vector<int>& keys, std::size_t index,
                              const std::optional<TeacherJudgement>& previous) {
  const auto at = [&](std::size_t i) {
    const int frame = keys.at(i);
    if (frame < 0 || static_cast<std::size_t>(frame) >= ego.size()) {
      throw std::out_of_range(clip.folder + ": key frame " + std::to_string(frame) + " has no ego state");
    }
    return ego[static_cast<std::size_t>(frame)].ego;
  };
  KeyFrameFacts facts;
  facts.frame = keys.at(index);
  facts.time_s = facts.frame / clip.fps;
  facts.ego = at(index);
  facts.views = clip.views;
  if (index > 0) {
    const std::array<float, 4> before = at(index - 1);
    facts.ego_change.emplace();
    for (std::size_t i = 0; i < 4; ++i) (*facts.ego_change)[i] = facts.ego[i] - before[i];
    facts.since_previous_s = (facts.frame - keys[index - 1]) / clip.fps;
    facts.previous = previous;
    facts.previous_failed = !previous.has_value();
  }
  return facts;
}

std::string frame_message(const PromptTemplate& prompt, const KeyFrameFacts& facts) {
  char time[32];
  std::snprintf(time, sizeof(time), "%.1f", facts.time_s);
  return render_frame_message(prompt, {{"time_s", time},
                                       {"views", views_text(facts.views)},
                                       {"ego_state", ego_state_text(facts.ego)},
                                       {"ego_motion", ego_motion_text(facts)},
                                       {"previous_judgement", previous_text(facts)}});
}

nlohmann::json answer_schema() {
  return {{"type", "object"},
          {"properties",
           {{"unsafe", {{"type", "boolean"}}},
            {"confidence", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}},
            {"rule", {{"type", "string"}, {"enum", {"emergency_vehicle", "school_bus", "construction_zone", "none"}}}},
            {"reason", {{"type", "string"}}}}},
          {"required", {"unsafe", "confidence", "rule", "reason"}},
          {"additionalProperties", false}};
}

nlohmann::json chat_request(const VlmConfig& config, const PromptTemplate& prompt, const KeyFrameFacts& facts,
                            const std::vector<std::string>& jpeg_views) {
  if (jpeg_views.size() != facts.views.size()) throw std::logic_error("chat_request: one image per view");
  nlohmann::json content = nlohmann::json::array();
  content.push_back({{"type", "text"}, {"text", frame_message(prompt, facts)}});
  for (const std::string& jpeg : jpeg_views) {
    content.push_back({{"type", "image_url"}, {"image_url", {{"url", "data:image/jpeg;base64," + base64(jpeg)}}}});
  }
  return {{"model", config.model},
          {"messages",
           {{{"role", "system"}, {"content", prompt.system}}, {{"role", "user"}, {"content", std::move(content)}}}},
          {"temperature", config.temperature},
          {"max_tokens", config.max_tokens},
          {"response_format",
           {{"type", "json_schema"},
            {"json_schema", {{"name", "semantic_risk_judgement"}, {"strict", true}, {"schema", answer_schema()}}}}}};
}

void append_format_reminder(nlohmann::json& request, const std::string& rejected_content, const std::string& problem) {
  if (!rejected_content.empty()) request["messages"].push_back({{"role", "assistant"}, {"content", rejected_content}});
  request["messages"].push_back(
      {{"role", "user"},
       {"content", "Your answer could not be used: " + problem +
                       ". Answer again with only the JSON object {\"unsafe\": true or false, \"confidence\": 0 to 1, "
                       "\"rule\": \"emergency_vehicle\", \"school_bus\", \"construction_zone\" or \"none\", "
                       "\"reason\": \"one short sentence\"} and no other text."}});
}

}  // namespace lsre::label
