// The CAN risk frame's decoder on any frame: no crash, and what it takes for
// sound (CRC right) holds values the encoder can send.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "lsre/daemon/risk_frame.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return 0;
  lsre::hal::CanFrame frame;
  frame.fd = (data[0] & 1) != 0;
  frame.length = static_cast<std::uint8_t>(std::min<std::size_t>(size - 3, frame.fd ? 64 : 8));
  const auto data_id = static_cast<std::uint16_t>(data[1] | data[2] << 8);
  std::memcpy(frame.data.data(), data + 3, frame.length);
  const lsre::daemon::DecodedRiskFrame decoded = lsre::daemon::decode_risk_frame(frame, data_id);
  if (decoded.sound()) {
    if (!(decoded.risk >= 0.0F && decoded.risk <= 1.0F) && !std::isnan(decoded.risk)) std::abort();
    if (decoded.counter > 14 || frame.fd || frame.length != 8) std::abort();
  }
  return 0;
}
