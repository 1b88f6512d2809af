// CLOCK_MONOTONIC in plain int64 nanoseconds, and an absolute-time sleep on it.
// Every timestamp in rt/ is of this clock, so values from different threads
// compare directly.
#pragma once

#include <cstdint>

namespace lsre::rt {

/// Nanoseconds on CLOCK_MONOTONIC (never jumps; counts from boot).
/// Served by the vDSO: no system call, safe on the hot path.
[[nodiscard]] std::int64_t monotonic_now_ns() noexcept;

/// Nanoseconds on CLOCK_REALTIME (wall-clock time, for stamps others read;
/// it jumps when the clock is set, so never for measuring ages). vDSO too.
[[nodiscard]] std::int64_t realtime_now_ns() noexcept;

/// Sleeps until the absolute CLOCK_MONOTONIC time `deadline_ns`
/// (clock_nanosleep with TIMER_ABSTIME, resumed after signals). Returns at once
/// when the deadline has passed.
void sleep_until_ns(std::int64_t deadline_ns) noexcept;

inline constexpr std::int64_t kNanosecondsPerMicrosecond = 1'000;
inline constexpr std::int64_t kNanosecondsPerMillisecond = 1'000'000;
inline constexpr std::int64_t kNanosecondsPerSecond = 1'000'000'000;

}  // namespace lsre::rt
