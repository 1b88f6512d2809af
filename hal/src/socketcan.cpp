// SocketCan (see socketcan.hpp).
#include "lsre/hal/socketcan.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace lsre::hal {
namespace {

constexpr std::int64_t kNanosecondsPerSecond = 1'000'000'000;
constexpr std::int64_t kLongestWait = 3600 * kNanosecondsPerSecond;  // longer waits are clamped to this

std::int64_t to_nanoseconds(const timespec& time) noexcept {
  return static_cast<std::int64_t>(time.tv_sec) * kNanosecondsPerSecond + time.tv_nsec;
}

timespec to_timespec(std::int64_t nanoseconds) noexcept {
  if (nanoseconds < 0) nanoseconds = 0;
  return {static_cast<time_t>(nanoseconds / kNanosecondsPerSecond),
          static_cast<long>(nanoseconds % kNanosecondsPerSecond)};
}

std::int64_t clock_ns(clockid_t clock) noexcept {
  timespec now{};
  clock_gettime(clock, &now);
  return to_nanoseconds(now);
}

/// The kernel stamps received frames with CLOCK_REALTIME; the tick compares
/// ages on CLOCK_MONOTONIC, which never jumps when the vehicle's time syncs.
/// The frame's age is taken from the realtime clock and carried over; if the
/// clock was stepped between the stamp and this read, the age makes no sense
/// (negative, or longer than a frame can wait in a socket) and the read time
/// is used instead, so a stamp never lands in the future.
std::int64_t realtime_to_monotonic(std::int64_t realtime_ns) noexcept {
  constexpr std::int64_t kLongestPlausibleWait = kNanosecondsPerSecond;
  const std::int64_t monotonic_now = clock_ns(CLOCK_MONOTONIC);
  const std::int64_t age = clock_ns(CLOCK_REALTIME) - realtime_ns;
  if (age < 0 || age > kLongestPlausibleWait) return monotonic_now;
  return monotonic_now - age;
}

/// The largest id a frame or filter may carry: 11 or 29 bits. Bit 29 and up
/// are flags to the kernel (error, remote, extended; in a filter, inversion).
canid_t id_mask(bool extended) noexcept { return extended ? CAN_EFF_MASK : CAN_SFF_MASK; }

/// ENETDOWN: the interface is down. ENODEV: it was removed. ENXIO: it was
/// removed earlier and the socket, unbound by the kernel, has none left.
bool is_interface_gone(int error_number) noexcept {
  return error_number == ENETDOWN || error_number == ENODEV || error_number == ENXIO;
}

[[noreturn]] void fail(const std::string& interface, const char* call) {
  const int error_number = errno;
  throw CanSocketError(interface + ": " + call + " failed: " + std::strerror(error_number), error_number);
}

void set_option(int socket, int level, int name, const void* value, socklen_t size, const std::string& interface,
                const char* what) {
  if (setsockopt(socket, level, name, value, size) != 0) fail(interface, what);
}

std::vector<can_filter> kernel_filters(const std::vector<CanIdFilter>& filters, const std::string& interface) {
  std::vector<can_filter> result;
  for (const CanIdFilter& filter : filters) {
    if (filter.id > id_mask(filter.extended)) {
      char id[16];
      std::snprintf(id, sizeof(id), "0x%X", filter.id);
      throw CanSocketError(
          interface + ": filter id " + id + " does not fit " + (filter.extended ? "29" : "11") + " bits", EINVAL);
    }
    // The mask includes the EFF flag so that 0x123 does not also pass 0x00000123 extended.
    const canid_t id_mask = filter.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
    result.push_back({filter.id | (filter.extended ? CAN_EFF_FLAG : 0U), id_mask | CAN_EFF_FLAG});
  }
  return result;
}

void from_kernel(const canfd_frame& raw, bool fd, CanFrame& frame) noexcept {
  frame.error = (raw.can_id & CAN_ERR_FLAG) != 0;
  frame.extended = frame.error || (raw.can_id & CAN_EFF_FLAG) != 0;  // candump prints error ids with 8 digits
  frame.remote = !frame.error && (raw.can_id & CAN_RTR_FLAG) != 0;
  frame.id = raw.can_id & (frame.error ? CAN_ERR_MASK : frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  frame.fd = fd;
  frame.fd_flags = fd ? static_cast<std::uint8_t>(raw.flags & (CANFD_BRS | CANFD_ESI)) : 0;
  frame.length = static_cast<std::uint8_t>(std::min<unsigned>(raw.len, fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN));
  std::memcpy(frame.data.data(), raw.data, frame.length);
  std::memset(frame.data.data() + frame.length, 0, frame.data.size() - frame.length);
}

canfd_frame to_kernel(const CanFrame& frame) noexcept {
  canfd_frame raw{};
  raw.can_id = frame.id;
  if (frame.error) {
    raw.can_id = (frame.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  } else {
    if (frame.extended) raw.can_id |= CAN_EFF_FLAG;
    if (frame.remote) raw.can_id |= CAN_RTR_FLAG;
  }
  raw.len = frame.length;
  if (frame.fd) raw.flags = frame.fd_flags & (CANFD_BRS | CANFD_ESI);
  std::memcpy(raw.data, frame.data.data(), std::min<std::size_t>(frame.length, CANFD_MAX_DLEN));
  return raw;
}

}  // namespace

SocketCan::SocketCan(const SocketCanOptions& options) : interface_(options.interface) {
  if (interface_.empty() || interface_.size() >= IFNAMSIZ) {
    throw CanSocketError("SocketCAN: interface name '" + interface_ + "' is empty or longer than 15 characters",
                         EINVAL);
  }
  socket_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (socket_ < 0) fail(interface_, "socket(PF_CAN, SOCK_RAW, CAN_RAW) (is the kernel's can-raw module loaded?)");
  try {
    interface_index_ = static_cast<int>(if_nametoindex(interface_.c_str()));
    if (interface_index_ == 0) fail(interface_, "if_nametoindex (no such interface)");

    const std::vector<can_filter> filters = kernel_filters(options.filters, interface_);
    if (!filters.empty()) {
      set_option(socket_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                 static_cast<socklen_t>(filters.size() * sizeof(can_filter)), interface_, "setsockopt(CAN_RAW_FILTER)");
    }
    const can_err_mask_t error_mask = options.receive_error_frames ? CAN_ERR_MASK : 0U;
    set_option(socket_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof(error_mask), interface_,
               "setsockopt(CAN_RAW_ERR_FILTER)");
    if (options.accept_fd_frames) {
      const int on = 1;
      // A kernel without CAN FD refuses this; the socket then carries classic frames only.
      fd_frames_ = setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) == 0;
    }
    const int on = 1;
    set_option(socket_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on), interface_, "setsockopt(SO_RXQ_OVFL)");
    const int stamping = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE | SOF_TIMESTAMPING_RX_HARDWARE |
                         SOF_TIMESTAMPING_RAW_HARDWARE;
    if (setsockopt(socket_, SOL_SOCKET, SO_TIMESTAMPING, &stamping, sizeof(stamping)) != 0) {
      set_option(socket_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on), interface_, "setsockopt(SO_TIMESTAMPNS)");
    }

    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = interface_index_;
    if (bind(socket_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) fail(interface_, "bind");

    // A bind while the interface was down left an ENETDOWN pending; if it is
    // up by now that report is stale and would make the first receive fail.
    if (interface_up()) {
      int pending = 0;
      socklen_t size = sizeof(pending);
      getsockopt(socket_, SOL_SOCKET, SO_ERROR, &pending, &size);
    }

    epoll_ = epoll_create1(EPOLL_CLOEXEC);
    if (epoll_ < 0) fail(interface_, "epoll_create1");
    epoll_event event{};
    event.events = EPOLLIN;
    if (epoll_ctl(epoll_, EPOLL_CTL_ADD, socket_, &event) != 0) fail(interface_, "epoll_ctl");
  } catch (...) {
    if (epoll_ >= 0) close(epoll_);
    close(socket_);
    throw;
  }
}

SocketCan::~SocketCan() {
  close(epoll_);
  close(socket_);
}

bool SocketCan::interface_up() const noexcept {
  ifreq request{};
  std::memcpy(request.ifr_name, interface_.c_str(), interface_.size() + 1);
  if (ioctl(socket_, SIOCGIFFLAGS, &request) != 0) return false;
  return (request.ifr_flags & IFF_UP) != 0;
}

bool SocketCan::wait_readable(std::int64_t timeout_ns) noexcept {
  timeout_ns = std::clamp<std::int64_t>(timeout_ns, 0, kLongestWait);
  epoll_event event{};
  const timespec timeout = to_timespec(timeout_ns);
  int ready = epoll_pwait2(epoll_, &event, 1, &timeout, nullptr);
  // Kernels before 5.11 (ENOSYS), or a seccomp filter that does not know the
  // call (EPERM): epoll_wait, at millisecond resolution, rounded up.
  if (ready < 0 && (errno == ENOSYS || errno == EPERM)) {
    ready = epoll_wait(epoll_, &event, 1, static_cast<int>((timeout_ns + 999'999) / 1'000'000));
  }
  return ready > 0;  // EPOLLERR counts too: the next recvmsg reports the error
}

CanReceiveStatus SocketCan::receive(CanFrame& frame, std::int64_t timeout_ns) noexcept {
  canfd_frame raw{};
  iovec buffer{&raw, sizeof(raw)};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(scm_timestamping)) + CMSG_SPACE(sizeof(std::uint32_t))];
  msghdr message{};
  message.msg_iov = &buffer;
  message.msg_iovlen = 1;

  ssize_t bytes = -1;
  bool waited = false;
  bool retried_stale_error = false;
  for (;;) {
    message.msg_control = control;
    message.msg_controllen = sizeof(control);
    bytes = recvmsg(socket_, &message, MSG_DONTWAIT);
    if (bytes >= 0) break;
    // The kernel reports an ENETDOWN once, on the next call, even when the
    // interface is up again by then; the binding survives, so read on.
    if (errno == ENETDOWN && !retried_stale_error && interface_up()) {
      retried_stale_error = true;
      continue;
    }
    if (errno != EAGAIN || waited) break;
    if (!wait_readable(timeout_ns)) return CanReceiveStatus::timeout;
    waited = true;
  }
  if (bytes < 0) {
    error_number_ = errno;
    if (error_number_ == EAGAIN || error_number_ == EINTR) return CanReceiveStatus::timeout;
    return is_interface_gone(error_number_) ? CanReceiveStatus::interface_down : CanReceiveStatus::failed;
  }
  if (bytes != CAN_MTU && bytes != CANFD_MTU) {
    error_number_ = EPROTO;
    return CanReceiveStatus::failed;
  }

  from_kernel(raw, bytes == CANFD_MTU, frame);
  frame.timestamp_ns = 0;
  frame.hardware_timestamp_ns = 0;
  for (cmsghdr* header = CMSG_FIRSTHDR(&message); header != nullptr; header = CMSG_NXTHDR(&message, header)) {
    if (header->cmsg_level != SOL_SOCKET) continue;
    if (header->cmsg_type == SO_TIMESTAMPING) {
      scm_timestamping stamps{};
      std::memcpy(&stamps, CMSG_DATA(header), sizeof(stamps));
      frame.timestamp_ns = realtime_to_monotonic(to_nanoseconds(stamps.ts[0]));
      frame.hardware_timestamp_ns = to_nanoseconds(stamps.ts[2]);
    } else if (header->cmsg_type == SO_TIMESTAMPNS) {
      timespec stamp{};
      std::memcpy(&stamp, CMSG_DATA(header), sizeof(stamp));
      frame.timestamp_ns = realtime_to_monotonic(to_nanoseconds(stamp));
    } else if (header->cmsg_type == SO_RXQ_OVFL) {
      std::memcpy(&dropped_frames_, CMSG_DATA(header), sizeof(dropped_frames_));
    }
  }
  if (frame.timestamp_ns <= 0) frame.timestamp_ns = clock_ns(CLOCK_MONOTONIC);  // no stamp: the time we read it
  return CanReceiveStatus::frame;
}

CanSendStatus SocketCan::send(const CanFrame& frame, std::int64_t max_wait_ns) noexcept {
  const bool id_fits = frame.error ? frame.id <= CAN_ERR_MASK : frame.id <= id_mask(frame.extended);
  if (!id_fits || frame.length > (frame.fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN) || (frame.fd && !fd_frames_) ||
      (frame.fd && frame.remote)) {
    error_number_ = EINVAL;
    return CanSendStatus::failed;
  }
  max_wait_ns = std::clamp<std::int64_t>(max_wait_ns, 0, kLongestWait);
  const canfd_frame raw = to_kernel(frame);
  const std::size_t size = frame.fd ? CANFD_MTU : CAN_MTU;  // a classic frame is the first CAN_MTU bytes
  const std::int64_t deadline = clock_ns(CLOCK_MONOTONIC) + max_wait_ns;
  bool retried_stale_error = false;
  for (;;) {
    if (write(socket_, &raw, size) == static_cast<ssize_t>(size)) return CanSendStatus::sent;
    error_number_ = errno;
    if (is_interface_gone(error_number_)) {
      // The kernel reports an ENETDOWN once, on the next call, even when the
      // interface is up again by then: that report is stale, the write can be retried.
      if (error_number_ == ENETDOWN && !retried_stale_error && interface_up()) {
        retried_stale_error = true;
        continue;
      }
      return CanSendStatus::interface_down;
    }
    if (error_number_ != EAGAIN && error_number_ != ENOBUFS && error_number_ != EINTR) return CanSendStatus::failed;
    const std::int64_t remaining = deadline - clock_ns(CLOCK_MONOTONIC);
    if (remaining <= 0) return CanSendStatus::busy;
    if (error_number_ == EAGAIN) {
      pollfd writable{socket_, POLLOUT, 0};
      const timespec timeout = to_timespec(remaining);
      ppoll(&writable, 1, &timeout, nullptr);
    } else {
      // A full queue in the driver gives ENOBUFS, which poll does not wait
      // out: retry in short steps until the deadline.
      const timespec pause = to_timespec(std::min<std::int64_t>(remaining, 200'000));
      nanosleep(&pause, nullptr);
    }
  }
}

}  // namespace lsre::hal
