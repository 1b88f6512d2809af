// What a SocketCAN error frame says (linux/can/error.h): the error classes
// in its id, the controller state in data[1], the error counters in data[6]
// and data[7]. The CAN thread turns these into bus-health counters; bus-off
// and error-passive are what a safety monitor must not ignore.
#pragma once

#include <cstdint>

#include "lsre/hal/can_frame.hpp"

namespace lsre::hal {

struct CanErrorFrame {
  bool transmit_timeout = false;
  bool lost_arbitration = false;
  bool controller_problem = false;
  bool protocol_violation = false;
  bool transceiver_problem = false;
  bool no_acknowledge = false;
  bool bus_off = false;
  bool bus_error = false;
  bool restarted = false;
  // controller state (when controller_problem)
  bool receive_overflow = false;
  bool transmit_overflow = false;
  bool error_warning = false;  ///< receive or transmit error counter at the warning level (96)
  bool error_passive = false;  ///< receive or transmit error counter at the passive level (128)
  bool back_to_error_active = false;
  bool has_counters = false;  ///< the two counters below are valid
  std::uint8_t transmit_errors = 0;
  std::uint8_t receive_errors = 0;
};

/// Decodes an error frame (frame.error set); all false for any other frame.
[[nodiscard]] CanErrorFrame decode_error_frame(const CanFrame& frame) noexcept;

}  // namespace lsre::hal
