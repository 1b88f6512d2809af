// The receiving side of the risk frame on any stream of frames and delays:
// a frame is usable only when it decodes sound with the risk frame's id and
// follows the last sound frame's counter by 1..max_counter_step; a timeout
// comes only after timeout_ns without a usable frame, once per silence; the
// counts add up to the frames received.
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "lsre/daemon/risk_frame_receiver.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using lsre::daemon::RiskFrameStatus;
  if (size < 2) return 0;
  lsre::daemon::RiskFrameReceiverSettings settings;
  settings.data_id = 0x1A0;
  settings.max_counter_step = static_cast<std::uint8_t>(1 + data[0] % 14);
  settings.timeout_ns = 300'000'000;
  lsre::daemon::RiskFrameReceiver receiver(settings, 0);
  std::int64_t now_ns = 0;
  std::int64_t last_usable_ns = 0;
  std::uint64_t frames = 0;
  bool have_counter = false;
  std::uint8_t last_counter = 0;
  // Each record: a delay byte (x 10 ms), a flags byte (id, FD, length), 8 data bytes.
  for (std::size_t at = 1; at + 10 <= size; at += 10) {
    now_ns += static_cast<std::int64_t>(data[at]) * 10'000'000;
    const RiskFrameStatus timeout = receiver.check_timeout(now_ns);
    if (timeout == RiskFrameStatus::timeout) {
      if (now_ns - last_usable_ns < settings.timeout_ns) std::abort();
      have_counter = false;
    }
    const std::uint8_t flags = data[at + 1];
    lsre::hal::CanFrame frame;
    frame.id = (flags & 1) != 0 ? settings.can_id + 1 : settings.can_id;
    frame.fd = (flags & 2) != 0;
    frame.length = static_cast<std::uint8_t>((flags & 4) != 0 ? flags >> 4 : 8);
    std::memcpy(frame.data.data(), data + at + 2, 8);
    if ((flags & 8) != 0) frame.data[0] = lsre::daemon::risk_frame_crc(frame.data.data(), settings.data_id);
    const lsre::daemon::RiskFrameCheck check = receiver.receive(frame, now_ns);
    ++frames;
    const lsre::daemon::DecodedRiskFrame decoded = lsre::daemon::decode_risk_frame(frame, settings.data_id);
    const bool sound = decoded.sound() && frame.id == settings.can_id;
    if (check.usable()) {
      if (!sound || !have_counter) std::abort();
      const int step = (decoded.counter + 15 - last_counter) % 15;
      if (step < 1 || step > settings.max_counter_step || check.lost != step - 1) std::abort();
      last_usable_ns = now_ns;
    }
    if (sound) {
      have_counter = true;
      last_counter = decoded.counter;
    } else if (check.status != RiskFrameStatus::wrong_crc && check.status != RiskFrameStatus::malformed) {
      std::abort();
    }
  }
  if (receiver.counts().frames() != frames) std::abort();
  return 0;
}
