// CanReceiver: the body of the CAN thread. It owns a SocketCan, hands every
// received frame to a handler (the EgoStateDecoder, a recorder), keeps the
// bus-health counters the daemon publishes. When the interface goes down it
// waits, with back-off, until it is up again (the binding survives); when
// the interface disappears it closes the socket and reopens it, with
// back-off, until the interface is back. Nothing it does touches the tick; the tick reads the
// decoder's Seqlock and these counters.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>

#include "lsre/hal/can_frame.hpp"
#include "lsre/hal/reconnect_backoff.hpp"
#include "lsre/hal/socketcan.hpp"

namespace lsre::hal {

/// Counters written by the CAN thread and read by anyone (relaxed atomics:
/// each is a statistic on its own, none orders other data).
struct CanBusHealth {
  std::atomic<std::uint64_t> frames{0};        ///< data and remote frames handed on
  std::atomic<std::uint64_t> error_frames{0};  ///< error frames of any class
  std::atomic<std::uint64_t> bus_off_events{0};
  std::atomic<std::uint64_t> error_passive_events{0};
  std::atomic<std::uint64_t> controller_restarts{0};
  std::atomic<std::uint64_t> dropped_frames{0};    ///< by the kernel, socket queue full (SO_RXQ_OVFL)
  std::atomic<std::uint64_t> reconnects{0};        ///< successful reopens after the interface went away
  std::atomic<std::uint64_t> handler_failures{0};  ///< frames whose handler threw (the frame is lost to it)
  std::atomic<bool> connected{false};              ///< socket open and interface up
  std::atomic<bool> bus_off{false};  ///< since a bus-off frame, until a restart frame or the interface comes back up
  std::atomic<int> last_error_number{0};  ///< errno of the last failure
};

struct CanReceiverOptions {
  SocketCanOptions socket;
  std::int64_t first_retry_ns = 100'000'000;  ///< back-off after the interface goes away: 0.1 s doubling ...
  std::int64_t max_retry_ns = 2'000'000'000;  ///< ... to 2 s
  std::int64_t stop_poll_ns = 50'000'000;     ///< how often run() looks at request_stop()
};

class CanReceiver {
 public:
  using FrameHandler = std::function<void(const CanFrame&)>;

  /// Opens the socket once, so that a wrong interface name fails at start-up:
  /// throws CanSocketError naming the interface and the call. Throws
  /// std::invalid_argument for an empty handler or non-positive times.
  CanReceiver(CanReceiverOptions options, FrameHandler on_frame);

  /// Receives until request_stop(); reconnects with back-off on its own. Call on the CAN thread.
  void run() noexcept;

  /// From any thread; run() returns within stop_poll_ns.
  void request_stop() noexcept { stop_.store(true, std::memory_order_relaxed); }

  [[nodiscard]] const CanBusHealth& health() const noexcept { return health_; }

 private:
  void handle(const CanFrame& frame) noexcept;
  bool reopen() noexcept;
  void mark_connected() noexcept;
  void wait_before_retry() noexcept;

  CanReceiverOptions options_;
  FrameHandler on_frame_;
  std::unique_ptr<SocketCan> socket_;
  ReconnectBackoff backoff_;
  std::uint64_t dropped_before_ = 0;  // drops counted by sockets already closed
  CanBusHealth health_;
  std::atomic<bool> stop_{false};
};

}  // namespace lsre::hal
