// Retry decisions (see retry_policy.hpp).
#include "lsre/label/retry_policy.hpp"

#include <curl/curl.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

namespace lsre::label {

double backoff_delay_s(const BackoffPolicy& policy, int retry, std::optional<double> retry_after_s,
                       double uniform01) noexcept {
  const double doubled = policy.initial_s * std::pow(2.0, std::max(0, retry - 1));
  const double ceiling = std::min(policy.max_s, doubled);
  const double delay = 0.5 * ceiling + 0.5 * ceiling * std::clamp(uniform01, 0.0, 1.0);
  if (retry_after_s) return std::max(delay, std::min(*retry_after_s, kMaxRetryAfterS));
  return delay;
}

std::optional<double> parse_retry_after(const std::string& value, std::time_t now) {
  const auto begin = value.find_first_not_of(" \t");
  if (begin == std::string::npos) return std::nullopt;
  const auto end = value.find_last_not_of(" \t\r\n");
  if (end == std::string::npos || end < begin) return std::nullopt;
  const std::string text = value.substr(begin, end - begin + 1);
  if (std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c) != 0; })) {
    if (text.size() > 9) return kMaxRetryAfterS;
    long seconds = 0;
    std::from_chars(text.data(), text.data() + text.size(), seconds);
    return static_cast<double>(seconds);
  }
  const std::time_t when = curl_getdate(text.c_str(), nullptr);
  if (when == -1) return std::nullopt;
  return std::max(0.0, std::difftime(when, now));
}

bool is_transient_status(long status) noexcept {
  return status == 408 || status == 425 || status == 429 ||
         (status >= 500 && status <= 599 && status != 501 && status != 505);
}

bool is_endpoint_error(long status) noexcept { return status == 401 || status == 403 || status == 404; }

}  // namespace lsre::label
