// The E2E profile 1 checks of a received risk frame (see risk_frame_receiver.hpp).
#include "lsre/daemon/risk_frame_receiver.hpp"

namespace lsre::daemon {

const char* risk_frame_status_name(RiskFrameStatus status) noexcept {
  switch (status) {
    case RiskFrameStatus::ok:
      return "ok";
    case RiskFrameStatus::ok_some_lost:
      return "some lost";
    case RiskFrameStatus::initial:
      return "initial";
    case RiskFrameStatus::repeated:
      return "repeated";
    case RiskFrameStatus::wrong_sequence:
      return "wrong sequence";
    case RiskFrameStatus::wrong_crc:
      return "wrong CRC";
    case RiskFrameStatus::malformed:
      return "malformed";
    case RiskFrameStatus::timeout:
      return "timeout";
    case RiskFrameStatus::waiting:
      return "waiting";
  }
  return "unknown";
}

RiskFrameReceiver::RiskFrameReceiver(const RiskFrameReceiverSettings& settings, std::int64_t now_ns) noexcept
    : settings_(settings), last_usable_ns_(now_ns) {}

RiskFrameCheck RiskFrameReceiver::receive(const hal::CanFrame& frame, std::int64_t now_ns) noexcept {
  RiskFrameCheck check;
  check.frame = decode_risk_frame(frame, settings_.data_id);
  if (frame.id != settings_.can_id) {
    check.status = RiskFrameStatus::malformed;
    check.problem = "another CAN id than the risk frame's";
  } else if (!has_risk_frame_shape(frame)) {
    check.status = RiskFrameStatus::malformed;  // no CRC to speak of
    check.problem = check.frame.problem;
  } else if (!check.frame.crc_ok) {
    check.status = RiskFrameStatus::wrong_crc;
  } else if (check.frame.problem != nullptr) {
    check.status = RiskFrameStatus::malformed;
    check.problem = check.frame.problem;
  } else {
    check.status = follow_sequence(check.frame.counter, check.lost);
  }
  if (check.usable()) {
    last_usable_ns_ = now_ns;
    timed_out_ = false;
  }
  count(check);
  return check;
}

RiskFrameStatus RiskFrameReceiver::follow_sequence(std::uint8_t counter, std::uint8_t& lost) noexcept {
  const bool had_counter = have_counter_;
  const std::uint8_t step =
      static_cast<std::uint8_t>((counter + kAliveCounterValues - last_counter_) % kAliveCounterValues);
  last_counter_ = counter;
  have_counter_ = true;
  if (!had_counter) return RiskFrameStatus::initial;
  if (step == 0) return RiskFrameStatus::repeated;
  if (step == 1) return RiskFrameStatus::ok;
  if (step <= settings_.max_counter_step) {
    lost = static_cast<std::uint8_t>(step - 1);
    return RiskFrameStatus::ok_some_lost;
  }
  // The jump is the new reference: the next frame after it is in sequence
  // again (profile 1 resynchronises on the frame that broke the sequence).
  return RiskFrameStatus::wrong_sequence;
}

RiskFrameStatus RiskFrameReceiver::check_timeout(std::int64_t now_ns) noexcept {
  if (now_ns - last_usable_ns_ < settings_.timeout_ns) return RiskFrameStatus::waiting;
  if (timed_out_) return RiskFrameStatus::waiting;
  timed_out_ = true;
  have_counter_ = false;  // after a silence the old counter says nothing about the next frame
  ++counts_.timeouts;
  return RiskFrameStatus::timeout;
}

void RiskFrameReceiver::count(const RiskFrameCheck& check) noexcept {
  switch (check.status) {
    case RiskFrameStatus::ok:
      ++counts_.ok;
      break;
    case RiskFrameStatus::ok_some_lost:
      ++counts_.ok;
      counts_.lost += check.lost;
      break;
    case RiskFrameStatus::initial:
      ++counts_.initial;
      break;
    case RiskFrameStatus::repeated:
      ++counts_.repeated;
      break;
    case RiskFrameStatus::wrong_sequence:
      ++counts_.wrong_sequence;
      break;
    case RiskFrameStatus::wrong_crc:
      ++counts_.wrong_crc;
      break;
    case RiskFrameStatus::malformed:
      ++counts_.malformed;
      break;
    case RiskFrameStatus::timeout:
    case RiskFrameStatus::waiting:
      break;
  }
}

}  // namespace lsre::daemon
