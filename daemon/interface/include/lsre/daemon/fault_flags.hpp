// The fault bits lsred publishes (DDS fault_flags, and their summary in the
// CAN frame): the Monitor's own (bits 0-3, models::MonitorFault) and the
// daemon's findings about its inputs and itself. Any of them makes the
// report FAULT: lsred never reports SAFE on missing or broken input.
#pragma once

#include <cstdint>

namespace lsre::daemon {

enum DaemonFault : std::uint32_t {
  // bits 0-3: models::MonitorFault (input not finite, missing view, model not finite, plan invalid)
  kFaultCameraFront = 1U << 4,  ///< some fault on this view; the kind is in the bits below
  kFaultCameraLeft = 1U << 5,
  kFaultCameraRight = 1U << 6,
  kFaultCameraRear = 1U << 7,
  kFaultCameraNoFrame = 1U << 8,
  kFaultCameraStale = 1U << 9,
  kFaultCameraFrozen = 1U << 10,
  kFaultCameraExposure = 1U << 11,  ///< black or saturated
  kFaultCameraWrongSize = 1U << 12,
  kFaultEgoStale = 1U << 13,       ///< a CAN quantity not received within its timeout
  kFaultEgoOutOfRange = 1U << 14,  ///< a CAN quantity outside its DBC range
  kFaultCanBusOff = 1U << 15,
  kFaultCanDisconnected = 1U << 16,  ///< the CAN interface is down or gone
  kFaultTickStalled = 1U << 17,      ///< seen by the watchdog thread, published by the publisher, not by the tick
  kFaultSensorSnapshot = 1U << 18,   ///< the ego state could not be read consistently this tick
  kFaultNotRunning = 1U << 19,       ///< lsred is starting or stopping: no assessment
};

inline constexpr std::uint32_t kMonitorFaultBits = 0xFU;
inline constexpr std::uint32_t kCameraFaultBits = 0x1FF0U;

/// The one-byte summary in the CAN frame (config/lsre_output.dbc, FaultSummary).
enum FaultSummary : std::uint8_t {
  kSummaryModel = 1U << 0,  ///< any Monitor fault
  kSummaryCamera = 1U << 1,
  kSummaryEgoStale = 1U << 2,
  kSummaryEgoOutOfRange = 1U << 3,
  kSummaryCanBus = 1U << 4,  ///< bus-off or disconnected
  kSummaryTickStalled = 1U << 5,
  kSummaryOther = 1U << 7,
};

/// Every summary bit summarise_faults can set; a receiver refuses the others.
inline constexpr std::uint8_t kSummaryBitsSent = kSummaryModel | kSummaryCamera | kSummaryEgoStale |
                                                 kSummaryEgoOutOfRange | kSummaryCanBus | kSummaryTickStalled |
                                                 kSummaryOther;

[[nodiscard]] constexpr std::uint8_t summarise_faults(std::uint32_t faults) noexcept {
  std::uint8_t summary = 0;
  if ((faults & kMonitorFaultBits) != 0) summary |= kSummaryModel;
  if ((faults & kCameraFaultBits) != 0) summary |= kSummaryCamera;
  if ((faults & kFaultEgoStale) != 0) summary |= kSummaryEgoStale;
  if ((faults & kFaultEgoOutOfRange) != 0) summary |= kSummaryEgoOutOfRange;
  if ((faults & (kFaultCanBusOff | kFaultCanDisconnected)) != 0) summary |= kSummaryCanBus;
  if ((faults & kFaultTickStalled) != 0) summary |= kSummaryTickStalled;
  if ((faults & (kFaultSensorSnapshot | kFaultNotRunning)) != 0) summary |= kSummaryOther;
  return summary;
}

}  // namespace lsre::daemon
