// Error frame decoding (see can_error_frame.hpp).
#include "lsre/hal/can_error_frame.hpp"

#include <linux/can/error.h>

namespace lsre::hal {

CanErrorFrame decode_error_frame(const CanFrame& frame) noexcept {
  CanErrorFrame result;
  if (!frame.error) return result;
  const std::uint32_t classes = frame.id;
  result.transmit_timeout = (classes & CAN_ERR_TX_TIMEOUT) != 0;
  result.lost_arbitration = (classes & CAN_ERR_LOSTARB) != 0;
  result.controller_problem = (classes & CAN_ERR_CRTL) != 0;
  result.protocol_violation = (classes & CAN_ERR_PROT) != 0;
  result.transceiver_problem = (classes & CAN_ERR_TRX) != 0;
  result.no_acknowledge = (classes & CAN_ERR_ACK) != 0;
  result.bus_off = (classes & CAN_ERR_BUSOFF) != 0;
  result.bus_error = (classes & CAN_ERR_BUSERROR) != 0;
  result.restarted = (classes & CAN_ERR_RESTARTED) != 0;
  const std::uint8_t controller = frame.length > 1 ? frame.data[1] : 0;
  if (result.controller_problem) {
    result.receive_overflow = (controller & CAN_ERR_CRTL_RX_OVERFLOW) != 0;
    result.transmit_overflow = (controller & CAN_ERR_CRTL_TX_OVERFLOW) != 0;
    result.error_warning = (controller & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0;
    result.error_passive = (controller & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
    result.back_to_error_active = (controller & CAN_ERR_CRTL_ACTIVE) != 0;
  }
  result.has_counters = (classes & CAN_ERR_CNT) != 0 && frame.length >= 8;
  if (result.has_counters) {
    result.transmit_errors = frame.data[6];
    result.receive_errors = frame.data[7];
  }
  return result;
}

}  // namespace lsre::hal
