// The chat-completions client (see chat_completions_client.hpp).
#include "lsre/label/chat_completions_client.hpp"

#include <strings.h>
#include <algorithm>
#include <chrono>

#include <cstring>
#include <ctime>
#include <mutex>
#include <stdexcept>
#include <string_view>
#include <thread>

namespace lsre::label {
namespace {

// Answers larger than this are refused: an answer is a few hundred bytes.
constexpr std::size_t kMaxResponseBytes = 16U << 20;

void initialise_curl_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (curl_global_init(CURL_GLOBAL_DEFAULT) != CURLE_OK) throw std::runtime_error("curl_global_init failed");
  });
}

// The callbacks run inside libcurl's C code: nothing may be thrown through it.
std::size_t append_body(char* data, std::size_t size, std::size_t count, void* attempt) noexcept {
  auto& body = static_cast<HttpAttempt*>(attempt)->body;
  if (body.size() + size * count > kMaxResponseBytes) return 0;  // CURLE_WRITE_ERROR
  try {
    body.append(data, size * count);
  } catch (...) {
    return 0;
  }
  return size * count;
}

std::size_t read_header(char* data, std::size_t size, std::size_t count, void* attempt) noexcept {
  constexpr std::string_view kName = "retry-after:";
  const std::string_view line(data, size * count);
  if (line.size() > kName.size() && strncasecmp(line.data(), kName.data(), kName.size()) == 0) {
    try {
      static_cast<HttpAttempt*>(attempt)->retry_after_s =
          parse_retry_after(std::string(line.substr(kName.size())), std::time(nullptr));
    } catch (...) {
      // An unreadable Retry-After is ignored: the back-off still applies.
    }
  }
  return size * count;
}

int abort_when_stopped(void* stop, curl_off_t, curl_off_t, curl_off_t, curl_off_t) noexcept {
  return static_cast<const std::atomic<bool>*>(stop)->load(std::memory_order_relaxed) ? 1 : 0;
}

/// Transport errors that no retry fixes: the URL, the protocol, TLS.
bool is_permanent(CURLcode code) noexcept {
  switch (code) {
    case CURLE_UNSUPPORTED_PROTOCOL:
    case CURLE_URL_MALFORMAT:
    case CURLE_COULDNT_RESOLVE_HOST:
    case CURLE_SSL_CONNECT_ERROR:
    case CURLE_PEER_FAILED_VERIFICATION:
    case CURLE_SSL_CERTPROBLEM:
    case CURLE_SSL_CIPHER:
    case CURLE_SSL_CACERT_BADFILE:
    case CURLE_SSL_ISSUER_ERROR:
    case CURLE_WRITE_ERROR:
      return true;
    default:
      return false;
  }
}

std::string excerpt(const std::string& body) {
  std::string text = body.substr(0, 200);
  for (char& c : text) {
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  }
  return text;
}

}  // namespace

ChatCompletionsClient::ChatCompletionsClient(const VlmConfig& config, std::string api_key,
                                             const std::atomic<bool>& stop)
    : config_(config),
      url_(config.base_url + "/chat/completions"),
      api_key_(std::move(api_key)),
      stop_(stop),
      jitter_(std::random_device{}()) {
  initialise_curl_once();
  curl_ = curl_easy_init();
  if (curl_ == nullptr) throw std::runtime_error("curl_easy_init failed");
  headers_ = curl_slist_append(headers_, "Content-Type: application/json");
  headers_ = curl_slist_append(headers_, "Accept: application/json");
  // Without this, libcurl waits for "100 Continue" before sending a body over 1 MiB.
  headers_ = curl_slist_append(headers_, "Expect:");
  // The key lives in this header list: it is never logged or written.
  if (!api_key_.empty()) headers_ = curl_slist_append(headers_, ("Authorization: Bearer " + api_key_).c_str());
  curl_easy_setopt(curl_, CURLOPT_URL, url_.c_str());
  curl_easy_setopt(curl_, CURLOPT_HTTPHEADER, headers_);
  curl_easy_setopt(curl_, CURLOPT_ERRORBUFFER, error_buffer_.data());
  curl_easy_setopt(curl_, CURLOPT_CONNECTTIMEOUT_MS, static_cast<long>(config.connect_timeout_s * 1000.0));
  curl_easy_setopt(curl_, CURLOPT_TIMEOUT_MS, static_cast<long>(config.request_timeout_s * 1000.0));
  curl_easy_setopt(curl_, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(curl_, CURLOPT_WRITEFUNCTION, append_body);
  curl_easy_setopt(curl_, CURLOPT_HEADERFUNCTION, read_header);
  curl_easy_setopt(curl_, CURLOPT_XFERINFOFUNCTION, abort_when_stopped);
  curl_easy_setopt(curl_, CURLOPT_XFERINFODATA, &stop_);
  curl_easy_setopt(curl_, CURLOPT_NOPROGRESS, 0L);
}

ChatCompletionsClient::~ChatCompletionsClient() {
  curl_slist_free_all(headers_);
  curl_easy_cleanup(curl_);
}

HttpAttempt ChatCompletionsClient::post_once(const std::string& body) {
  HttpAttempt attempt;
  curl_easy_setopt(curl_, CURLOPT_POSTFIELDS, body.data());
  curl_easy_setopt(curl_, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(body.size()));
  curl_easy_setopt(curl_, CURLOPT_WRITEDATA, &attempt);
  curl_easy_setopt(curl_, CURLOPT_HEADERDATA, &attempt);
  const auto start = std::chrono::steady_clock::now();
  error_buffer_[0] = '\0';
  const CURLcode code = curl_easy_perform(curl_);
  attempt.latency_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (code == CURLE_ABORTED_BY_CALLBACK) {
    attempt.stopped = true;
  } else if (code != CURLE_OK) {
    attempt.error = error_buffer_[0] != '\0' ? error_buffer_.data() : curl_easy_strerror(code);
    if (code == CURLE_WRITE_ERROR) attempt.error = "the response is larger than 16 MiB";
    attempt.transient = !is_permanent(code);
  } else {
    curl_easy_getinfo(curl_, CURLINFO_RESPONSE_CODE, &attempt.status);
  }
  return attempt;
}

std::string ChatCompletionsClient::without_key(std::string text) const {
  if (api_key_.empty()) return text;
  for (std::size_t at = text.find(api_key_); at != std::string::npos; at = text.find(api_key_, at)) {
    text.replace(at, api_key_.size(), "***");
  }
  return text;
}

void ChatCompletionsClient::wait(double seconds) const {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!stop_.load(std::memory_order_relaxed) && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

PostResult ChatCompletionsClient::post(const std::string& body, ClientStats& stats) {
  PostResult result;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int attempt_number = 1;
  for (;; ++attempt_number) {
    ++stats.requests;
    const HttpAttempt attempt = post_once(body);
    if (attempt.stopped) {
      result.stopped = true;
      return result;
    }
    if (attempt.status == 200) {
      stats.latencies_s.push_back(attempt.latency_s);
      result.body = attempt.body;
      return result;
    }
    result.problem = without_key(
        attempt.status == 0 ? attempt.error : "HTTP " + std::to_string(attempt.status) + ": " + excerpt(attempt.body));
    const bool transient = attempt.status == 0 ? attempt.transient : is_transient_status(attempt.status);
    if ((attempt.status == 0 && !attempt.transient) || is_endpoint_error(attempt.status)) {
      result.endpoint_error = true;
      return result;
    }
    if (!transient || attempt_number == config_.max_attempts) break;
    ++stats.retries;
    wait(backoff_delay_s({config_.backoff_initial_s, config_.backoff_max_s}, attempt_number, attempt.retry_after_s,
                         uniform(jitter_)));
    if (stop_.load(std::memory_order_relaxed)) {
      result.stopped = true;
      return result;
    }
  }
  result.problem += " (" + std::to_string(attempt_number) + (attempt_number == 1 ? " attempt)" : " attempts)");
  return result;
}

}  // namespace lsre::label
