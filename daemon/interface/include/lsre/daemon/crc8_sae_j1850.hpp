// CRC-8 SAE J1850 (polynomial 0x1D, not reflected; as a standalone CRC
// initial value 0xFF and final XOR 0xFF, check value 0x4B for "123456789"):
// the polynomial of AUTOSAR E2E profile 1, which protects lsred's CAN frame
// with a register start of 0x00 and no final XOR (risk_frame.cpp says why).
// Table-free: eight shifts a byte, for nine bytes a tick.
#pragma once

#include <cstdint>
#include <span>

namespace lsre::daemon {

/// Continues a CRC over `bytes`; start with kCrc8Initial, finish with ^ kCrc8FinalXor.
[[nodiscard]] constexpr std::uint8_t crc8_sae_j1850_update(std::uint8_t crc,
                                                           std::span<const std::uint8_t> bytes) noexcept {
  for (std::uint8_t byte : bytes) {
    crc ^= byte;
    for (int bit = 0; bit < 8; ++bit) {
      crc = static_cast<std::uint8_t>((crc & 0x80U) != 0 ? (crc << 1) ^ 0x1DU : crc << 1);
    }
  }
  return crc;
}

inline constexpr std::uint8_t kCrc8Initial = 0xFF;
inline constexpr std::uint8_t kCrc8FinalXor = 0xFF;
/// E2E profile 1's register start (AUTOSAR start value 0xFF, not a first call); no final XOR.
inline constexpr std::uint8_t kE2eProfile1CrcStart = 0x00;

[[nodiscard]] constexpr std::uint8_t crc8_sae_j1850(std::span<const std::uint8_t> bytes) noexcept {
  return crc8_sae_j1850_update(kCrc8Initial, bytes) ^ kCrc8FinalXor;
}

}  // namespace lsre::daemon
