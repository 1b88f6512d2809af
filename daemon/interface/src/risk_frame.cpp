// The risk CAN frame (see risk_frame.hpp).
#include "lsre/daemon/risk_frame.hpp"

#include <array>
#include <cmath>
#include <limits>

#include "lsre/daemon/crc8_sae_j1850.hpp"
#include "lsre/daemon/fault_flags.hpp"

namespace lsre::daemon {
namespace {

constexpr std::uint8_t kRiskLargest = 250;  // 250 x 0.004 = 1.0

std::int16_t quantise_milli(float value) noexcept {
  if (!std::isfinite(value)) return kNotAvailable16;
  const float scaled = std::round(value * 1000.0F);
  if (scaled > 32767.0F) return 32767;  // saturates: a margin beyond ±32.767 says the same
  if (scaled < -32767.0F) return -32767;
  return static_cast<std::int16_t>(scaled);
}

/// The margin in 15 bits (two's complement), saturating at +-16.383.
std::uint16_t quantise_milli_15(float value) noexcept {
  if (!std::isfinite(value)) return static_cast<std::uint16_t>(kNotAvailable15) & 0x7FFFU;
  const float scaled = std::round(value * 1000.0F);
  const float clamped = scaled > 16383.0F ? 16383.0F : scaled < -16383.0F ? -16383.0F : scaled;
  return static_cast<std::uint16_t>(static_cast<std::int16_t>(clamped)) & 0x7FFFU;
}

float milli_value_15(std::uint16_t bits) noexcept {
  // Sign-extend the 15-bit field.
  const auto raw = static_cast<std::int16_t>((bits & 0x4000U) != 0 ? (bits | 0x8000U) : (bits & 0x7FFFU));
  return raw == kNotAvailable15 ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(raw) / 1000.0F;
}

std::uint8_t quantise_risk(float risk) noexcept {
  if (!std::isfinite(risk)) return kRiskNotAvailable;
  const float scaled = std::round(risk * 250.0F);
  return static_cast<std::uint8_t>(scaled < 0.0F ? 0.0F : scaled > 250.0F ? 250.0F : scaled);
}

float milli_value(std::uint8_t low, std::uint8_t high) noexcept {
  const auto raw = static_cast<std::int16_t>(static_cast<std::uint16_t>(low | (high << 8)));
  return raw == kNotAvailable16 ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(raw) / 1000.0F;
}

}  // namespace

std::uint8_t risk_frame_crc(const std::uint8_t* data, std::uint16_t data_id) noexcept {
  // E2E profile 1 chains AUTOSAR's Crc_CalculateCRC8 from a start value of
  // 0xFF with IsFirstCall = FALSE and XORs the result with 0xFF: the start
  // register is 0x00, and the library's final XOR and the profile's cancel.
  const std::array<std::uint8_t, 2> id_bytes = {static_cast<std::uint8_t>(data_id & 0xFFU),
                                                static_cast<std::uint8_t>(data_id >> 8)};
  std::uint8_t crc = crc8_sae_j1850_update(kE2eProfile1CrcStart, id_bytes);
  return crc8_sae_j1850_update(crc, std::span<const std::uint8_t>(data + 1, 7));
}

hal::CanFrame RiskFrameEncoder::encode(const RiskFrameContent& content) noexcept {
  hal::CanFrame frame;
  frame.id = can_id_;
  frame.extended = can_id_ > 0x7FF;
  frame.length = 8;
  auto& data = frame.data;
  data[1] =
      static_cast<std::uint8_t>(counter_ | (static_cast<std::uint8_t>(content.state) << 4) |
                                (content.rollout_cut_short ? 0x40U : 0U) | (content.deadline_missed ? 0x80U : 0U));
  const auto margin = static_cast<std::uint16_t>(quantise_milli_15(content.margin) | (content.warning ? 0x8000U : 0U));
  const auto value = static_cast<std::uint16_t>(quantise_milli(content.value));
  data[2] = static_cast<std::uint8_t>(margin & 0xFFU);
  data[3] = static_cast<std::uint8_t>(margin >> 8);
  data[4] = static_cast<std::uint8_t>(value & 0xFFU);
  data[5] = static_cast<std::uint8_t>(value >> 8);
  data[6] = quantise_risk(content.risk);
  data[7] = summarise_faults(content.faults);
  data[0] = risk_frame_crc(data.data(), data_id_);
  counter_ = static_cast<std::uint8_t>((counter_ + 1) % kAliveCounterValues);
  return frame;
}

DecodedRiskFrame decode_risk_frame(const hal::CanFrame& frame, std::uint16_t data_id) noexcept {
  DecodedRiskFrame decoded;
  if (!has_risk_frame_shape(frame)) {
    decoded.problem = "not an 8-byte classic CAN data frame";
    return decoded;
  }
  const auto& data = frame.data;
  decoded.crc_ok = data[0] == risk_frame_crc(data.data(), data_id);
  decoded.counter = data[1] & 0x0FU;
  decoded.state = static_cast<models::RiskState>((data[1] >> 4) & 0x3U);
  decoded.rollout_cut_short = (data[1] & 0x40U) != 0;
  decoded.deadline_missed = (data[1] & 0x80U) != 0;
  const auto margin_word = static_cast<std::uint16_t>(data[2] | (data[3] << 8));
  decoded.margin = milli_value_15(margin_word & 0x7FFFU);
  decoded.warning = (margin_word & 0x8000U) != 0;
  decoded.value = milli_value(data[4], data[5]);
  decoded.risk =
      data[6] == kRiskNotAvailable ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(data[6]) * 0.004F;
  decoded.fault_summary = data[7];
  if ((decoded.fault_summary & ~kSummaryBitsSent) != 0) decoded.problem = "a fault summary bit lsred never sets";
  if (decoded.counter == kAliveCounterValues) decoded.problem = "alive counter 15, which profile 1 never sends";
  if (data[6] > kRiskLargest && data[6] != kRiskNotAvailable) decoded.problem = "risk byte above 250 (1.0)";
  return decoded;
}

}  // namespace lsre::daemon
