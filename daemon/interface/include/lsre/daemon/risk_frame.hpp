// The CAN frame lsred sends every tick (docs/architecture.md section 7), protected as
// AUTOSAR E2E profile 1 protects a frame: a 4-bit alive counter (0..14, then
// 0 again) and a CRC-8 SAE J1850 over the 16-bit data id (low byte, then
// high byte) and data bytes 1..7. config/lsre_output.dbc describes it:
//   byte 0      Crc
//   byte 1      AliveCounter (bits 8-11), State (12-13), RolloutCutShort (14), DeadlineMissed (15)
//   bytes 2-3   Margin (bits 16-30), signed 15 bits, 0.001 per bit; -16384: not available;
//               EarlyWarning (bit 31)
//   bytes 4-5   Value, signed, 0.001 per bit; -32768: not available
//   byte 6      Risk, 0.004 per bit, 0..250; 255: not available
//   byte 7      FaultSummary (fault_flags.hpp)
#pragma once

#include <cstdint>

#include "lsre/hal/can_frame.hpp"
#include "lsre/models/monitor.hpp"

namespace lsre::daemon {

inline constexpr std::uint32_t kDefaultRiskFrameId = 0x3A0;
inline constexpr std::uint16_t kDefaultRiskFrameDataId = 0x1A0;  ///< the E2E data id in its CRC
/// E2E profile 1 counts 0..14 and then 0 again; 15 is never sent.
inline constexpr std::uint8_t kAliveCounterValues = 15;
inline constexpr std::int16_t kNotAvailable16 = -32768;
inline constexpr std::int16_t kNotAvailable15 = -16384;  ///< the margin's 15 bits
inline constexpr std::uint8_t kRiskNotAvailable = 255;

struct RiskFrameContent {
  models::RiskState state = models::RiskState::fault;
  bool warning = true;  ///< the early warning (on whenever the state is FAULT)
  float margin = 0.0F;
  float value = 0.0F;
  float risk = 1.0F;
  std::uint32_t faults = 0;  ///< DaemonFault and MonitorFault bits; summarised into one byte
  bool rollout_cut_short = false;
  bool deadline_missed = false;
};

class RiskFrameEncoder {
 public:
  RiskFrameEncoder(std::uint32_t can_id, std::uint16_t data_id) noexcept : can_id_(can_id), data_id_(data_id) {}

  /// The next frame; each call advances the alive counter. No allocation.
  [[nodiscard]] hal::CanFrame encode(const RiskFrameContent& content) noexcept;

 private:
  std::uint32_t can_id_;
  std::uint16_t data_id_;
  std::uint8_t counter_ = 0;
};

/// What a receiver reads back (tests, `lsre monitor`); NaN where not available.
struct DecodedRiskFrame {
  bool crc_ok = false;
  /// What makes the frame one lsred never sends, whatever its CRC: not 8
  /// bytes of classic CAN, alive counter 15, a risk byte in 251..254, a fault
  /// summary bit no fault maps to; null: none.
  const char* problem = nullptr;
  /// The CRC holds and nothing is out of what the sender sends.
  [[nodiscard]] bool sound() const noexcept { return crc_ok && problem == nullptr; }
  std::uint8_t counter = 0;
  models::RiskState state = models::RiskState::fault;
  bool warning = true;
  bool rollout_cut_short = false;
  bool deadline_missed = false;
  float margin = 0.0F;
  float value = 0.0F;
  float risk = 0.0F;
  std::uint8_t fault_summary = 0;
};

/// An 8-byte classic CAN data frame, the only shape the risk frame has.
[[nodiscard]] constexpr bool has_risk_frame_shape(const hal::CanFrame& frame) noexcept {
  return frame.length == 8 && !frame.remote && !frame.error && !frame.fd;
}

[[nodiscard]] DecodedRiskFrame decode_risk_frame(const hal::CanFrame& frame, std::uint16_t data_id) noexcept;

/// The E2E CRC of an 8-byte risk frame's bytes 1..7 under `data_id`.
[[nodiscard]] std::uint8_t risk_frame_crc(const std::uint8_t* data, std::uint16_t data_id) noexcept;

}  // namespace lsre::daemon
