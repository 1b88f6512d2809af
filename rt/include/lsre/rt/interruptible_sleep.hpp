// A sleep that a stop request cuts short: what threads that wait on devices use for back-off
// and pacing, so that shutting the daemon down never waits out a long delay.
#pragma once

#include <atomic>
#include <cstdint>

namespace lsre::rt {

/// Sleeps `duration_ns` in steps of at most `step_ns` (at least 1 ms),
/// returning early once `stop` is set. Returns false when it was stopped.
bool sleep_unless_stopped(std::int64_t duration_ns, const std::atomic<bool>& stop,
                          std::int64_t step_ns = 20'000'000) noexcept;

}  // namespace lsre::rt
