// CanReceiver (see can_receiver.hpp).
#include "lsre/hal/can_receiver.hpp"

#include "lsre/hal/can_error_frame.hpp"
#include "lsre/rt/interruptible_sleep.hpp"

namespace lsre::hal {

CanReceiver::CanReceiver(CanReceiverOptions options, FrameHandler on_frame)
    : options_(std::move(options)),
      on_frame_(std::move(on_frame)),
      socket_(std::make_unique<SocketCan>(options_.socket)),
      backoff_(options_.first_retry_ns, options_.max_retry_ns) {
  health_.connected.store(socket_->interface_up(), std::memory_order_relaxed);
}

void CanReceiver::run() noexcept {
  CanFrame frame;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (socket_ == nullptr && !reopen()) {
      rt::sleep_unless_stopped(backoff_.next_delay_ns(), stop_, options_.stop_poll_ns);
      continue;
    }
    const CanReceiveStatus status = socket_->receive(frame, options_.stop_poll_ns);
    if (status == CanReceiveStatus::frame) {
      handle(frame);
      health_.dropped_frames.store(dropped_before_ + socket_->dropped_frames(), std::memory_order_relaxed);
    } else if (status == CanReceiveStatus::interface_down || status == CanReceiveStatus::failed) {
      health_.last_error_number.store(socket_->error_number(), std::memory_order_relaxed);
      health_.connected.store(false, std::memory_order_relaxed);
      dropped_before_ += socket_->dropped_frames();
      socket_.reset();  // reopened below, after the first back-off delay
      rt::sleep_unless_stopped(backoff_.next_delay_ns(), stop_, options_.stop_poll_ns);
    }
  }
}

bool CanReceiver::reopen() noexcept {
  try {
    auto socket = std::make_unique<SocketCan>(options_.socket);
    if (!socket->interface_up()) return false;  // bound to a down interface it would only report ENETDOWN
    socket_ = std::move(socket);
  } catch (const CanSocketError& error) {
    health_.last_error_number.store(error.error_number(), std::memory_order_relaxed);
    return false;
  } catch (...) {  // std::bad_alloc: try again later like any other failure
    return false;
  }
  backoff_.reset();
  health_.reconnects.fetch_add(1, std::memory_order_relaxed);
  health_.connected.store(true, std::memory_order_relaxed);
  return true;
}

void CanReceiver::handle(const CanFrame& frame) noexcept {
  if (!frame.error) {
    health_.frames.fetch_add(1, std::memory_order_relaxed);
  } else {
    health_.error_frames.fetch_add(1, std::memory_order_relaxed);
    const CanErrorFrame error = decode_error_frame(frame);
    if (error.bus_off) {
      health_.bus_off_events.fetch_add(1, std::memory_order_relaxed);
      health_.bus_off.store(true, std::memory_order_relaxed);
    }
    if (error.error_passive) health_.error_passive_events.fetch_add(1, std::memory_order_relaxed);
    if (error.restarted || error.back_to_error_active) {
      if (error.restarted) health_.controller_restarts.fetch_add(1, std::memory_order_relaxed);
      health_.bus_off.store(false, std::memory_order_relaxed);
    }
  }
  on_frame_(frame);
}

}  // namespace lsre::hal
