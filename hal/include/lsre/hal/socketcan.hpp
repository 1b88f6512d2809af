// SocketCan: one CAN_RAW socket on a SocketCAN interface (can0, vcan0, ...).
// Non-blocking, waited on with epoll; kernel filters for the ids the caller
// needs; error frames (bus-off, controller problems, restarts) delivered as
// frames with `error` set; receive time stamps from the kernel (hardware
// stamps too when the driver offers them); the kernel's drop counter
// (SO_RXQ_OVFL); CAN FD frames accepted. Sending waits a bounded time for
// room, never longer. Reconnecting after the interface goes away is the
// CanReceiver's job, one level up.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "lsre/hal/can_frame.hpp"

namespace lsre::hal {

/// A SocketCAN call that failed at open, naming the interface and the call.
class CanSocketError : public std::runtime_error {
 public:
  CanSocketError(const std::string& message, int error_number)
      : std::runtime_error(message), error_number_(error_number) {}
  [[nodiscard]] int error_number() const noexcept { return error_number_; }

 private:
  int error_number_;
};

/// One id the kernel lets through, exactly (data and remote frames).
struct CanIdFilter {
  std::uint32_t id = 0;
  bool extended = false;
};

struct SocketCanOptions {
  std::string interface;
  std::vector<CanIdFilter> filters;  ///< empty: every frame
  bool receive_error_frames = true;
  bool accept_fd_frames = true;
};

enum class CanReceiveStatus : std::uint8_t {
  frame,           ///< `frame` holds a new frame
  timeout,         ///< nothing arrived within the wait
  interface_down,  ///< ENETDOWN, ENODEV or ENXIO: close and reopen (with back-off)
  failed,          ///< another error; error_number() says which
};

enum class CanSendStatus : std::uint8_t {
  sent,
  busy,            ///< no room in the transmit queue within the wait; the frame was not sent
  interface_down,  ///< ENETDOWN, ENODEV or ENXIO: reopen the socket
  failed,          ///< another error, or a frame this socket cannot carry (FD on a classic socket)
};

class SocketCan {
 public:
  /// Opens and binds the socket. Throws CanSocketError naming the interface
  /// and the failing call (no such interface, no CAN support in the kernel,
  /// ...) or the filter id that does not fit 11 or 29 bits. The interface may
  /// be down: receive() then says interface_down.
  explicit SocketCan(const SocketCanOptions& options);
  ~SocketCan();
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;

  /// Waits at most `timeout_ns` (at most an hour) for a frame. No allocation, no exception.
  /// frame.timestamp_ns is the kernel's receive stamp mapped onto
  /// CLOCK_MONOTONIC (the clock the tick compares against);
  /// frame.hardware_timestamp_ns the controller's own stamp, 0 when none.
  CanReceiveStatus receive(CanFrame& frame, std::int64_t timeout_ns) noexcept;

  /// Sends `frame`, waiting at most `max_wait_ns` (at most an hour) for room.
  /// No allocation, no exception. An error left pending by an interface that
  /// went down and came back up is cleared, and the frame sent. An id that
  /// does not fit its 11 or 29 bits, a remote FD frame or a length beyond 8
  /// (64 for FD) is refused (failed, EINVAL): it would go out as another frame.
  CanSendStatus send(const CanFrame& frame, std::int64_t max_wait_ns) noexcept;

  /// Whether the interface is up now (SIOCGIFFLAGS).
  [[nodiscard]] bool interface_up() const noexcept;

  /// Frames the kernel dropped for this socket because its queue was full.
  /// The kernel tells with the next frame it queues, so a count shows once a
  /// frame after the drops has been received.
  [[nodiscard]] std::uint32_t dropped_frames() const noexcept { return dropped_frames_; }
  /// errno of the last receive or send that returned `failed` or `interface_down`.
  [[nodiscard]] int error_number() const noexcept { return error_number_; }
  [[nodiscard]] const std::string& interface() const noexcept { return interface_; }
  /// The socket's file descriptor, for options this class does not set (SO_RCVBUF, SO_PRIORITY).
  [[nodiscard]] int native_handle() const noexcept { return socket_; }

 private:
  bool wait_readable(std::int64_t timeout_ns) noexcept;

  std::string interface_;
  int socket_ = -1;
  int epoll_ = -1;
  int interface_index_ = 0;
  bool fd_frames_ = false;
  std::uint32_t dropped_frames_ = 0;
  int error_number_ = 0;
};

}  // namespace lsre::hal
