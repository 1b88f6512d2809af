// An HTTP client for one OpenAI-compatible chat-completions endpoint, over
// libcurl: POST <base_url>/chat/completions with the key as a bearer token,
// per-attempt timeouts, retries with back-off on 429, 5xx, timeouts and
// refused connections, and an abort of the transfer in flight when the run is
// stopped (libcurl checks about once a second while a transfer is idle, so a
// stop takes up to a second). One client per thread (a curl handle is not
// shared). The key never appears in what the client reports: it is replaced
// by "***" in every problem text.
#pragma once

#include <curl/curl.h>

#include <array>
#include <atomic>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "lsre/label/retry_policy.hpp"
#include "lsre/label/vlm_config.hpp"

namespace lsre::label {

/// One HTTP exchange.
struct HttpAttempt {
  long status = 0;  ///< 0: no HTTP response (see error)
  std::string body;
  std::optional<double> retry_after_s;
  std::string error;      ///< the transport error (timeout, connection refused, ...)
  bool transient = true;  ///< for a transport error: whether a retry may help (not for TLS or URL errors)
  double latency_s = 0.0;
  bool stopped = false;  ///< aborted because the run was stopped
};

/// What all attempts of one request came to.
struct PostResult {
  std::optional<std::string> body;  ///< a 200 response's body
  std::string problem;              ///< otherwise, the last attempt's status or error
  bool stopped = false;
  bool endpoint_error = false;  ///< 401, 403, 404, a TLS or URL error: nothing will succeed
};

/// Counters of a client; summed over clients at the end of a run.
struct ClientStats {
  long requests = 0;  ///< every attempt that went out, retries and aborted ones included
  long retries = 0;
  std::vector<double> latencies_s;  ///< of the attempts answered with 200
};

class ChatCompletionsClient {
 public:
  /// `stop` is polled during transfers and back-off waits.
  ChatCompletionsClient(const VlmConfig& config, std::string api_key, const std::atomic<bool>& stop);
  ~ChatCompletionsClient();
  ChatCompletionsClient(const ChatCompletionsClient&) = delete;
  ChatCompletionsClient& operator=(const ChatCompletionsClient&) = delete;

  /// One POST.
  [[nodiscard]] HttpAttempt post_once(const std::string& body);

  /// post_once until a 200, an error that a retry cannot fix, max_attempts, or a stop.
  [[nodiscard]] PostResult post(const std::string& body, ClientStats& stats);

  [[nodiscard]] const std::string& url() const noexcept { return url_; }

 private:
  void wait(double seconds) const;
  [[nodiscard]] std::string without_key(std::string text) const;

  VlmConfig config_;
  std::string url_;
  std::string api_key_;  // only to keep it out of problem texts
  std::array<char, CURL_ERROR_SIZE> error_buffer_{};
  const std::atomic<bool>& stop_;
  CURL* curl_ = nullptr;
  curl_slist* headers_ = nullptr;
  std::mt19937_64 jitter_;
};

}  // namespace lsre::label
