// sleep_unless_stopped (see interruptible_sleep.hpp).
#include "lsre/rt/interruptible_sleep.hpp"

#include <algorithm>
#include <ctime>

namespace lsre::rt {

bool sleep_unless_stopped(std::int64_t duration_ns, const std::atomic<bool>& stop, std::int64_t step_ns) noexcept {
  step_ns = std::max<std::int64_t>(step_ns, 1'000'000);  // a step of 0 would never end
  while (duration_ns > 0) {
    if (stop.load(std::memory_order_relaxed)) return false;
    const std::int64_t step = std::min(duration_ns, step_ns);
    const timespec pause{static_cast<time_t>(step / 1'000'000'000), static_cast<long>(step % 1'000'000'000)};
    nanosleep(&pause, nullptr);
    duration_ns -= step;
  }
  return !stop.load(std::memory_order_relaxed);
}

}  // namespace lsre::rt
