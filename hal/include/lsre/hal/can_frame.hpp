// CanFrame: one classic CAN or CAN FD frame as the HAL passes it around,
// with its receive time. Plain data, fixed size, no heap.
#pragma once

#include <array>
#include <cstdint>

namespace lsre::hal {

struct CanFrame {
  static constexpr std::uint8_t kBitRateSwitch = 0x1;        ///< CAN FD BRS flag
  static constexpr std::uint8_t kErrorStateIndicator = 0x2;  ///< CAN FD ESI flag

  std::uint32_t id = 0;  ///< 11-bit, 29-bit, or the error class bits of an error frame
  bool extended = false;
  bool remote = false;  ///< remote transmission request
  bool error = false;   ///< an error frame (bus-off, controller problems, ...)
  bool fd = false;      ///< CAN FD
  std::uint8_t fd_flags = 0;
  std::uint8_t length = 0;  ///< data bytes: 0..8, or 0..64 for CAN FD
  std::array<std::uint8_t, 64> data{};
  /// Receive time: in candump logs the CLOCK_REALTIME of the recording; from
  /// SocketCan the kernel's stamp mapped onto CLOCK_MONOTONIC, the tick's clock.
  std::int64_t timestamp_ns = 0;
  std::int64_t hardware_timestamp_ns = 0;  ///< the CAN controller's own clock; 0 when it gives none
};

/// Whether `bytes` is a length a CAN frame can carry: 0..8, or one of CAN
/// FD's data lengths (12, 16, 20, 24, 32, 48, 64); a DLC codes no other.
[[nodiscard]] constexpr bool is_can_data_length(int bytes) noexcept {
  if (bytes >= 0 && bytes <= 8) return true;
  for (const int fd_length : {12, 16, 20, 24, 32, 48, 64}) {
    if (bytes == fd_length) return true;
  }
  return false;
}

}  // namespace lsre::hal
