// RiskFrameReceiver: the receiving side of lsred's risk frame (risk_frame.hpp),
// for a consumer on the bus (a planner's ECU, a logger, `lsre monitor --can`).
// It checks each frame as AUTOSAR E2E profile 1 asks a receiver to: the CRC
// over the data id, the alive counter's range and its sequence (the next
// value, 14 wrapping to 0; repeated; some lost; a jump), the value ranges the
// sender keeps to, and a timeout. Only a frame that passes every check and
// follows the one before it carries data a consumer may use; anything else
// means "lsred's judgement is not known", never "safe".
//
// The timeout runs from the last usable frame, not the last frame: a sender
// frozen on one counter value, or one whose frames all fail their CRC, times
// out like a silent one.
//
// Plain data, no allocation, no exception, no lock: one receiver per thread.
#pragma once

#include <cstdint>

#include "lsre/daemon/risk_frame.hpp"

namespace lsre::daemon {

struct RiskFrameReceiverSettings {
  std::uint32_t can_id = kDefaultRiskFrameId;
  std::uint16_t data_id = kDefaultRiskFrameDataId;  ///< lsred.toml [can_output] data_id
  /// The largest counter step still taken as "frames lost" rather than a
  /// broken sequence (E2E profile 1's MaxDeltaCounter); 1 accepts no loss.
  std::uint8_t max_counter_step = 2;
  /// No usable frame for this long is a timeout (3 periods of 100 ms by default).
  std::int64_t timeout_ns = 300'000'000;
};

/// What one frame (or one timeout check) found. Only ok and ok_some_lost
/// make the frame's content usable.
enum class RiskFrameStatus : std::uint8_t {
  ok,              ///< the next counter after the last frame: usable
  ok_some_lost,    ///< the counter advanced 2..max_counter_step: usable, `lost` frames missed
  initial,         ///< sound, but the first since start, a timeout or a broken sequence: not yet usable
  repeated,        ///< the same counter as the last frame: a duplicate or a frozen sender
  wrong_sequence,  ///< the counter jumped beyond max_counter_step: the sender restarted or many frames were lost
  wrong_crc,       ///< the CRC does not hold: corrupt, or sent under another data id
  malformed,  ///< not a frame lsred sends: another id, not 8 bytes of classic CAN, counter 15, a value out of range
  timeout,    ///< (from check_timeout) no usable frame within timeout_ns
  waiting,    ///< (from check_timeout) no timeout now
};

/// The status's name as a person reads it ("ok", "some lost", "wrong CRC", ...).
[[nodiscard]] const char* risk_frame_status_name(RiskFrameStatus status) noexcept;

/// How many frames (and timeouts) ended in each status since the receiver began.
struct RiskFrameCounts {
  std::uint64_t ok = 0;    ///< ok and ok_some_lost
  std::uint64_t lost = 0;  ///< frames missed inside ok_some_lost steps
  std::uint64_t initial = 0;
  std::uint64_t repeated = 0;
  std::uint64_t wrong_sequence = 0;
  std::uint64_t wrong_crc = 0;
  std::uint64_t malformed = 0;
  std::uint64_t timeouts = 0;  ///< each silence counted once, however long
  [[nodiscard]] std::uint64_t frames() const noexcept {
    return ok + initial + repeated + wrong_sequence + wrong_crc + malformed;
  }
  /// Frames or silences that should not happen on a healthy bus.
  [[nodiscard]] std::uint64_t failures() const noexcept {
    return lost + repeated + wrong_sequence + wrong_crc + malformed + timeouts;
  }
};

struct RiskFrameCheck {
  RiskFrameStatus status = RiskFrameStatus::waiting;
  DecodedRiskFrame frame;  ///< as decoded; trust it only when usable()
  std::uint8_t lost = 0;   ///< with ok_some_lost: frames missed before this one
  /// With malformed: what is wrong, as a sentence fragment; null otherwise.
  const char* problem = nullptr;
  [[nodiscard]] bool usable() const noexcept {
    return status == RiskFrameStatus::ok || status == RiskFrameStatus::ok_some_lost;
  }
};

class RiskFrameReceiver {
 public:
  /// `now_ns` starts the first timeout: a sender that never speaks times out too.
  RiskFrameReceiver(const RiskFrameReceiverSettings& settings, std::int64_t now_ns) noexcept;

  /// Checks one received frame at `now_ns` (a monotonic clock, the same for every call).
  [[nodiscard]] RiskFrameCheck receive(const hal::CanFrame& frame, std::int64_t now_ns) noexcept;

  /// timeout once per silence when no usable frame arrived within timeout_ns,
  /// and the sequence must then be found again; waiting otherwise.
  [[nodiscard]] RiskFrameStatus check_timeout(std::int64_t now_ns) noexcept;

  [[nodiscard]] const RiskFrameCounts& counts() const noexcept { return counts_; }
  [[nodiscard]] const RiskFrameReceiverSettings& settings() const noexcept { return settings_; }

 private:
  RiskFrameStatus follow_sequence(std::uint8_t counter, std::uint8_t& lost) noexcept;
  void count(const RiskFrameCheck& check) noexcept;

  RiskFrameReceiverSettings settings_;
  RiskFrameCounts counts_;
  bool have_counter_ = false;  ///< a sound frame since start or the last resynchronisation
  std::uint8_t last_counter_ = 0;
  std::int64_t last_usable_ns_;  ///< or the start, before the first usable frame
  bool timed_out_ = false;       ///< the current silence has been reported
};

}  // namespace lsre::daemon
