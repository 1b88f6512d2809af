// CanReceiver (see can_receiver.hpp).
#include "lsre/hal/can_receiver.hpp"

#include <cerrno>
#include <stdexcept>

#include "lsre/hal/can_error_frame.hpp"
#include "lsre/rt/interruptible_sleep.hpp"

namespace lsre::hal {

CanReceiver::CanReceiver(CanReceiverOptions options, FrameHandler on_frame)
    : options_(std::move(options)),
      on_frame_(std::move(on_frame)),
      backoff_(options_.first_retry_ns, options_.max_retry_ns) {
  if (!on_frame_) throw std::invalid_argument("CAN receiver: no frame handler");
  if (options_.first_retry_ns <= 0 || options_.max_retry_ns <= 0 || options_.stop_poll_ns <= 0) {
    throw std::invalid_argument("CAN receiver: retry delays and the stop poll must be positive");
  }
  socket_ = std::make_unique<SocketCan>(options_.socket);
  health_.connected.store(socket_->interface_up(), std::memory_order_relaxed);
}

void CanReceiver::run() noexcept {
  CanFrame frame;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (socket_ == nullptr && !reopen()) {
      wait_before_retry();
      continue;
    }
    if (!health_.connected.load(std::memory_order_relaxed)) {
      // Down, not gone: the binding survives, so wait for the interface to come up.
      if (!socket_->interface_up()) {
        wait_before_retry();
        continue;
      }
      mark_connected();
    }
    const CanReceiveStatus status = socket_->receive(frame, options_.stop_poll_ns);
    if (status == CanReceiveStatus::frame) {
      handle(frame);
      health_.dropped_frames.store(dropped_before_ + socket_->dropped_frames(), std::memory_order_relaxed);
    } else if (status == CanReceiveStatus::interface_down || status == CanReceiveStatus::failed) {
      health_.last_error_number.store(socket_->error_number(), std::memory_order_relaxed);
      health_.connected.store(false, std::memory_order_relaxed);
      if (status == CanReceiveStatus::failed || socket_->error_number() != ENETDOWN) {
        // Gone (ENODEV, ENXIO) or broken: the kernel unbound the socket; open a new one.
        dropped_before_ += socket_->dropped_frames();
        socket_.reset();
      }
      wait_before_retry();
    }
  }
}

bool CanReceiver::reopen() noexcept {
  try {
    auto socket = std::make_unique<SocketCan>(options_.socket);
    if (!socket->interface_up()) return false;  // recreated but not up yet: try again later
    socket_ = std::move(socket);
  } catch (const CanSocketError& error) {
    health_.last_error_number.store(error.error_number(), std::memory_order_relaxed);
    return false;
  } catch (...) {  // std::bad_alloc: try again later like any other failure
    return false;
  }
  mark_connected();
  return true;
}

void CanReceiver::mark_connected() noexcept {
  backoff_.reset();
  health_.reconnects.fetch_add(1, std::memory_order_relaxed);
  // A controller that went bus-off is restarted by taking the interface down
  // and up, which sends no restart frame: the bus-off state ends here too.
  health_.bus_off.store(false, std::memory_order_relaxed);
  health_.connected.store(true, std::memory_order_relaxed);
}

void CanReceiver::wait_before_retry() noexcept {
  rt::sleep_unless_stopped(backoff_.next_delay_ns(), stop_, options_.stop_poll_ns);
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
  try {
    on_frame_(frame);
  } catch (...) {
    // A handler that throws (a recorder on a full disk) loses this frame, not the CAN thread.
    health_.handler_failures.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace lsre::hal
