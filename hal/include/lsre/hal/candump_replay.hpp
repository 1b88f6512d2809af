// CandumpReplay: a recorded bus played back into the same handler a live
// CanReceiver feeds (the EgoStateDecoder), two ways:
//  - lockstep: advance_to(t) hands over every frame logged up to log time t,
//    for deterministic evaluation in step with the camera frames;
//  - paced: run() hands each frame over at its logged time after the start,
//    on a thread, restamped on CLOCK_MONOTONIC as a live socket would stamp it.
// Lines the reader cannot parse are skipped and listed, never fatal. One
// thread uses a CandumpReplay: run() and the accessors are not for sharing.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lsre/hal/candump_log.hpp"

namespace lsre::hal {

class CandumpReplay {
 public:
  using FrameHandler = std::function<void(const CanFrame&)>;

  /// Opens the log (throws std::runtime_error naming the path when it cannot).
  CandumpReplay(const std::string& path, FrameHandler on_frame);

  /// Lockstep: hands over, with their logged stamps, all frames logged at or
  /// before `log_time_ns`; returns how many.
  std::size_t advance_to(std::int64_t log_time_ns);

  /// Paced: hands every remaining frame over at (its log time − the first
  /// frame's) / speed after the call, until the log ends or `stop` is set.
  /// Returns false when stopped early. Throws std::invalid_argument for a
  /// speed outside 0.001..10^6. Frames of a log that steps back in time follow at once.
  bool run(const std::atomic<bool>& stop, double speed = 1.0);

  /// Log time of the first frame (0 for an empty log).
  [[nodiscard]] std::int64_t first_log_time_ns() const noexcept { return first_log_time_ns_; }
  [[nodiscard]] bool finished() const noexcept { return !has_pending_; }
  [[nodiscard]] std::size_t frames_handed_over() const noexcept { return handed_over_; }
  [[nodiscard]] const std::vector<SkippedLine>& skipped() const noexcept { return reader_.skipped(); }

 private:
  void read_ahead();

  CandumpLogReader reader_;
  FrameHandler on_frame_;
  CandumpRecord pending_;  // the next frame, read ahead
  bool has_pending_ = false;
  std::int64_t first_log_time_ns_ = 0;
  std::size_t handed_over_ = 0;
};

}  // namespace lsre::hal
