// ScriptedVlmServer: a real HTTP server on 127.0.0.1 (cpp-httplib) that
// stands in for an OpenAI-compatible VLM endpoint in tests. It checks every
// request against the chat-completions schema lsre sends (roles, the four
// views as JPEG data URLs, response_format json_schema, the bearer key) and
// answers with scripted replies: answers, malformed content, refusals,
// truncation, 429 with Retry-After, 5xx, stalls past the client's timeout.
#pragma once

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>
#include <vector>

namespace lsre::test {

struct ScriptedReply {
  int status = 200;
  std::string content;  ///< the assistant's message content (status 200)
  std::string finish_reason = "stop";
  std::string refusal;      ///< non-empty: message.refusal
  std::string raw_body;     ///< non-empty: sent as is instead of a completion
  std::string retry_after;  ///< the Retry-After header, when set
  double delay_s = 0.0;     ///< wait before answering (a stall when past the client's timeout)

  static ScriptedReply answer(bool unsafe, double confidence, const std::string& rule) {
    ScriptedReply reply;
    reply.content = nlohmann::json{{"unsafe", unsafe},
                                   {"confidence", confidence},
                                   {"rule", rule},
                                   {"reason", unsafe ? "A rule is being broken." : "Nothing to obey."}}
                        .dump();
    return reply;
  }
  static ScriptedReply safe() { return answer(false, 0.8, "none"); }
  static ScriptedReply with_content(std::string content) {
    ScriptedReply reply;
    reply.content = std::move(content);
    return reply;
  }
  static ScriptedReply http(int status, std::string retry_after = {}) {
    ScriptedReply reply;
    reply.status = status;
    reply.raw_body = R"({"error": {"message": "scripted"}})";
    reply.retry_after = std::move(retry_after);
    return reply;
  }
  static ScriptedReply stall(double seconds) {
    ScriptedReply reply = safe();
    reply.delay_s = seconds;
    return reply;
  }
};

/// One request as the server saw it.
struct SeenRequest {
  nlohmann::json body;
  std::string authorization;
  std::string text;  ///< the frame message (the user's text part)
  std::size_t messages = 0;
};

namespace detail {

inline std::string decode_base64(const std::string& text) {
  static const std::string kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned value = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    const auto index = kAlphabet.find(c);
    if (index == std::string::npos) return {};
    value = (value << 6) | static_cast<unsigned>(index);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((value >> bits) & 0xFF);
    }
  }
  return out;
}

}  // namespace detail

class ScriptedVlmServer {
 public:
  /// `model` and `api_key` are what every request must carry; `image_size` the
  /// longer side each view must have.
  ScriptedVlmServer(std::string model, std::string api_key, int image_size)
      : model_(std::move(model)), api_key_(std::move(api_key)), image_size_(image_size) {
    server_.Post("/v1/chat/completions",
                 [this](const httplib::Request& request, httplib::Response& response) { handle(request, response); });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    // stop() does nothing before the accept loop runs: wait for it, so that the destructor cannot hang.
    while (!server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~ScriptedVlmServer() {
    server_.stop();
    thread_.join();
  }
  ScriptedVlmServer(const ScriptedVlmServer&) = delete;
  ScriptedVlmServer& operator=(const ScriptedVlmServer&) = delete;

  [[nodiscard]] int port() const noexcept { return port_; }
  [[nodiscard]] std::string base_url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }

  /// Replies in order; when the script runs out, `fallback`.
  void script(std::vector<ScriptedReply> replies, ScriptedReply fallback = ScriptedReply::safe()) {
    const std::lock_guard lock(mutex_);
    script_.assign(replies.begin(), replies.end());
    fallback_ = std::move(fallback);
  }

  /// Answers each request that the script does not (instead of the fallback).
  void respond_with(std::function<ScriptedReply(const SeenRequest&)> responder) {
    const std::lock_guard lock(mutex_);
    responder_ = std::move(responder);
  }

  [[nodiscard]] std::vector<SeenRequest> requests() const {
    const std::lock_guard lock(mutex_);
    return seen_;
  }
  /// Every way a request broke the schema; empty when all were right.
  [[nodiscard]] std::vector<std::string> violations() const {
    const std::lock_guard lock(mutex_);
    return violations_;
  }
  [[nodiscard]] int most_in_flight() const { return most_in_flight_.load(); }

 private:
  void handle(const httplib::Request& request, httplib::Response& response) {
    const int now_in_flight = ++in_flight_;
    int most = most_in_flight_.load();
    while (now_in_flight > most && !most_in_flight_.compare_exchange_weak(most, now_in_flight)) {
    }
    ScriptedReply reply;
    {
      const std::lock_guard lock(mutex_);
      seen_.push_back(check(request));
      if (script_.empty()) {
        reply = responder_ ? responder_(seen_.back()) : fallback_;
      } else {
        reply = script_.front();
        script_.pop_front();
      }
    }
    if (reply.delay_s > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(reply.delay_s));
    response.status = reply.status;
    if (!reply.retry_after.empty()) response.set_header("Retry-After", reply.retry_after);
    response.set_content(reply.raw_body.empty() ? completion(reply) : reply.raw_body, "application/json");
    --in_flight_;
  }

  static std::string completion(const ScriptedReply& reply) {
    nlohmann::json message = {{"role", "assistant"}, {"content", reply.content}};
    message["refusal"] = reply.refusal.empty() ? nlohmann::json(nullptr) : nlohmann::json(reply.refusal);
    return nlohmann::json{{"id", "chatcmpl-scripted"},
                          {"object", "chat.completion"},
                          {"choices", {{{"index", 0}, {"message", message}, {"finish_reason", reply.finish_reason}}}},
                          {"usage", {{"prompt_tokens", 1000}, {"completion_tokens", 40}, {"total_tokens", 1040}}}}
        .dump();
  }

  void violation(const std::string& problem) { violations_.push_back(problem); }

  /// Checks one request; called under the mutex.
  SeenRequest check(const httplib::Request& request) {
    SeenRequest seen;
    seen.authorization = request.get_header_value("Authorization");
    if (seen.authorization != (api_key_.empty() ? "" : "Bearer " + api_key_)) violation("wrong Authorization header");
    if (request.get_header_value("Content-Type") != "application/json") violation("Content-Type is not JSON");
    seen.body = nlohmann::json::parse(request.body, nullptr, false);
    const nlohmann::json& body = seen.body;
    if (!body.is_object()) {
      violation("the body is not a JSON object");
      return seen;
    }
    if (body.value("model", "") != model_) violation("wrong model");
    if (!body.contains("temperature") || !body["temperature"].is_number()) violation("no temperature");
    if (!body.contains("max_tokens") || !body["max_tokens"].is_number_integer()) violation("no max_tokens");
    check_response_format(body);
    if (!body.contains("messages") || !body["messages"].is_array() || body["messages"].size() < 2) {
      violation("fewer than two messages");
      return seen;
    }
    const nlohmann::json& messages = body["messages"];
    seen.messages = messages.size();
    if (messages[0].value("role", "") != "system" || !messages[0]["content"].is_string() ||
        messages[0]["content"].get<std::string>().empty()) {
      violation("the first message is not a system prompt");
    }
    seen.text = check_frame_message(messages[1]);
    for (std::size_t i = 2; i < messages.size(); ++i) {
      const std::string expected = i % 2 == 0 ? "assistant" : "user";
      if (messages[i].value("role", "") != expected && !(i == 2 && messages[i].value("role", "") == "user")) {
        violation("message " + std::to_string(i) + " has role " + messages[i].value("role", "?"));
      }
      if (!messages[i]["content"].is_string()) violation("message " + std::to_string(i) + " has no text");
    }
    return seen;
  }

  void check_response_format(const nlohmann::json& body) {
    const nlohmann::json format = body.value("response_format", nlohmann::json::object());
    const nlohmann::json schema = format.value("json_schema", nlohmann::json::object());
    if (format.value("type", "") != "json_schema" || !schema.value("strict", false) ||
        schema.value("name", "").empty()) {
      violation("response_format is not a strict json_schema");
      return;
    }
    const nlohmann::json& answer = schema["schema"];
    if (answer.value("type", "") != "object" || answer.value("additionalProperties", true) ||
        answer.value("required", nlohmann::json::array()).size() != 4) {
      violation("the answer schema is not the four-key object");
    }
  }

  std::string check_frame_message(const nlohmann::json& message) {
    if (message.value("role", "") != "user" || !message["content"].is_array()) {
      violation("the second message is not the user's frame");
      return {};
    }
    const nlohmann::json& parts = message["content"];
    if (parts.size() != 5 || parts[0].value("type", "") != "text") {
      violation("the frame is not one text part and four images");
      return {};
    }
    for (std::size_t i = 1; i < parts.size(); ++i) {
      const std::string url =
          parts[i].value("type", "") == "image_url" ? parts[i]["image_url"].value("url", "") : std::string();
      const std::string prefix = "data:image/jpeg;base64,";
      const std::string jpeg = url.rfind(prefix, 0) == 0 ? detail::decode_base64(url.substr(prefix.size())) : "";
      const cv::Mat image = cv::imdecode(std::vector<unsigned char>(jpeg.begin(), jpeg.end()), cv::IMREAD_COLOR);
      if (image.empty()) {
        violation("image part " + std::to_string(i) + " is not a JPEG data URL");
      } else if (std::max(image.cols, image.rows) != image_size_) {
        violation("image part " + std::to_string(i) + " is " + std::to_string(image.cols) + "x" +
                  std::to_string(image.rows));
      }
    }
    return parts[0].value("text", "");
  }

  std::string model_;
  std::string api_key_;
  int image_size_;
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::deque<ScriptedReply> script_;
  ScriptedReply fallback_ = ScriptedReply::safe();
  std::function<ScriptedReply(const SeenRequest&)> responder_;
  std::vector<SeenRequest> seen_;
  std::vector<std::string> violations_;
  std::atomic<int> in_flight_{0};
  std::atomic<int> most_in_flight_{0};
};

}  // namespace lsre::test
