// ReportPublisher: the publisher thread. It takes the tick's reports from an
// SpscRing and sends each on DDS and as the CAN risk frame, logs state
// changes, publishes the health topic once a second, and, when the watchdog
// says the tick has stalled, publishes FAULT reports itself (kFaultTickStalled)
// every period until the tick is back. It is the only thread that writes to
// DDS and to the CAN output, so the frame's alive counter stays in order.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>

#include "lsre/daemon/dds_link.hpp"
#include "lsre/daemon/risk_frame.hpp"
#include "lsre/daemon/tick_report.hpp"
#include "lsre/hal/socketcan.hpp"
#include "lsre/rt/spsc_ring.hpp"
#include "lsre/rt/watchdog.hpp"

namespace lsre::daemon {

/// What the publisher counts (relaxed atomics, read by the health source).
struct PublisherCounters {
  std::atomic<std::uint64_t> reports{0};
  std::atomic<std::uint64_t> ring_full{0};  ///< reports the tick could not hand over (counted by the tick)
  std::atomic<std::uint64_t> dds_failures{0};
  std::atomic<std::uint64_t> can_failures{0};
  std::atomic<std::uint64_t> stall_reports{0};  ///< FAULT reports published for a stalled tick
};

struct PublisherOutputs {
  DdsPublisher* dds = nullptr;    ///< null: no DDS (lockstep replay to a file)
  hal::SocketCan* can = nullptr;  ///< null: no CAN output
  std::uint32_t can_id = kDefaultRiskFrameId;
  std::uint16_t can_data_id = kDefaultRiskFrameDataId;
  std::int64_t can_send_timeout_ns = 2'000'000;
  std::function<void(const TickReport&)> on_report;  ///< optional: every published report (tests, replay output)
};

class ReportPublisher {
 public:
  static constexpr std::size_t kRingCapacity = 64;  // 6.4 s of reports at 10 Hz
  using Ring = rt::SpscRing<TickReport, kRingCapacity>;
  /// Builds the health report from the last tick's report (publisher thread, once a second).
  using HealthSource = std::function<HealthReport(const TickReport& last)>;

  ReportPublisher(PublisherOutputs outputs, std::int64_t period_ns, HealthSource health);

  /// The tick's side of the hand-over.
  [[nodiscard]] Ring& ring() noexcept { return ring_; }
  [[nodiscard]] PublisherCounters& counters() noexcept { return counters_; }

  /// The publisher thread's body: until `stop`, then drains the ring. Beats
  /// `heartbeat` (may be null) every pass, calls `between_passes` (may be empty) too.
  void run(const std::atomic<bool>& stop, rt::Heartbeat* heartbeat, const std::function<void()>& between_passes);

  /// Publishes one report now, from the calling thread (start-up warm-up,
  /// the final report). Not while run() is running on another thread.
  void publish(const TickReport& report);
  void publish_health();

  /// From the watchdog thread: the tick stalled (true) or is back (false).
  void set_tick_stalled(bool stalled) noexcept { tick_stalled_.store(stalled, std::memory_order_relaxed); }

 private:
  void publish_stall_report_if_due(std::int64_t now_ns);
  void log_state_change(const TickReport& report);

  PublisherOutputs outputs_;
  std::int64_t period_ns_;
  HealthSource health_;
  RiskFrameEncoder encoder_;
  Ring ring_;
  PublisherCounters counters_;
  std::atomic<bool> tick_stalled_{false};
  TickReport last_report_;
  std::uint64_t stall_tick_ = 0;  // the tick numbers stall reports take, after the last real one
  std::int64_t last_report_ns_ = 0;
  std::int64_t next_health_ns_ = 0;
  models::RiskState logged_state_ = models::RiskState::fault;
  bool logged_warning_ = true;
  std::uint32_t logged_faults_ = 0;
  bool logged_anything_ = false;
};

}  // namespace lsre::daemon
