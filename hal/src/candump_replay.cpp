// CandumpReplay (see candump_replay.hpp).
#include "lsre/hal/candump_replay.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lsre/rt/interruptible_sleep.hpp"
#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::hal {

CandumpReplay::CandumpReplay(const std::string& path, FrameHandler on_frame)
    : reader_(path), on_frame_(std::move(on_frame)) {
  read_ahead();
  if (has_pending_) first_log_time_ns_ = pending_.frame.timestamp_ns;
}

void CandumpReplay::read_ahead() { has_pending_ = reader_.next(pending_); }

std::size_t CandumpReplay::advance_to(std::int64_t log_time_ns) {
  std::size_t count = 0;
  while (has_pending_ && pending_.frame.timestamp_ns <= log_time_ns) {
    on_frame_(pending_.frame);
    ++count;
    read_ahead();
  }
  handed_over_ += count;
  return count;
}

bool CandumpReplay::run(const std::atomic<bool>& stop, double speed) {
  if (!(speed >= 1e-3 && speed <= 1e6)) throw std::invalid_argument("candump replay: speed must be in 0.001..10^6");
  const std::int64_t start_ns = rt::monotonic_now_ns();
  const std::int64_t log_start_ns = has_pending_ ? pending_.frame.timestamp_ns : 0;
  std::int64_t previous_due_ns = start_ns;
  while (has_pending_) {
    constexpr double kLongestOffsetNs = 1e17;  // about three years: far inside int64
    const double offset = static_cast<double>(pending_.frame.timestamp_ns - log_start_ns) / speed;
    // A log may step back in time: its frames then follow at once, never earlier than the one before.
    const std::int64_t due_ns =
        std::max(previous_due_ns, start_ns + static_cast<std::int64_t>(std::clamp(offset, 0.0, kLongestOffsetNs)));
    previous_due_ns = due_ns;
    if (!rt::sleep_unless_stopped(due_ns - rt::monotonic_now_ns(), stop)) return false;
    CanFrame frame = pending_.frame;
    frame.timestamp_ns = due_ns;
    on_frame_(frame);
    ++handed_over_;
    read_ahead();
  }
  return true;
}

}  // namespace lsre::hal
