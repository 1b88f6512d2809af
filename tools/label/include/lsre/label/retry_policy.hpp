// When to try an HTTP request again and how long to wait: exponential
// back-off with jitter (so that many clients that failed together do not
// return together), and the server's Retry-After when it asks for longer.
#pragma once

#include <ctime>
#include <optional>
#include <string>

namespace lsre::label {

struct BackoffPolicy {
  double initial_s = 1.0;
  double max_s = 60.0;
};

/// Longest Retry-After honoured; a server asking for more is waited on this long.
inline constexpr double kMaxRetryAfterS = 3600.0;

/// The wait before retry `retry` (1 for the first): half of
/// min(max_s, initial_s · 2^(retry − 1)) plus a random share of the other half
/// (`uniform01` in [0, 1)), or `retry_after_s` when that is longer.
[[nodiscard]] double backoff_delay_s(const BackoffPolicy& policy, int retry, std::optional<double> retry_after_s,
                                     double uniform01) noexcept;

/// A Retry-After value: delay-seconds ("120") or an HTTP-date, as seconds
/// from `now`. Empty when it is neither.
[[nodiscard]] std::optional<double> parse_retry_after(const std::string& value, std::time_t now);

/// 408, 425, 429 and 5xx but 501 and 505: the same request may well succeed later.
[[nodiscard]] bool is_transient_status(long status) noexcept;

/// 401, 403 and 404: no request to this endpoint will succeed (wrong key,
/// URL or model); the run stops instead of failing every key frame.
[[nodiscard]] bool is_endpoint_error(long status) noexcept;

}  // namespace lsre::label
