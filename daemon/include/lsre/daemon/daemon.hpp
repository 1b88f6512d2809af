// Daemon: lsred's wiring (docs/architecture.md sections 1 and 8). The constructor loads
// and checks everything the config names (model and its SHA-256, DBC and ego
// mapping, cameras, CAN, DDS) so that a mistake stops start-up with a clear
// message. run() then goes through the start-up order: warm the DDS writers,
// start the HAL and publisher threads and the watchdog, lock and pre-fault
// memory, set SCHED_FIFO and affinity, tell systemd READY=1, and run the
// 100 ms task on the calling thread until request_stop().
//
// Lockstep mode replays a clip tick by tick as fast as it can instead:
// every camera steps to the next frame, the CAN log to that frame's time,
// then one tick runs, with no deadline: the reports are those of Monitor on
// the clip, bit for bit.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "lsre/daemon/daemon_config.hpp"
#include "lsre/daemon/tick_report.hpp"
#include "lsre/rt/periodic_task.hpp"

namespace lsre::daemon {

struct DaemonOptions {
  bool lockstep = false;  ///< replay sources stepped by the tick, as fast as possible
  std::int64_t lockstep_rollout_budget_ns =
      0;                                      ///< lockstep: cut the rollout this long after the tick starts (0: never)
  bool publish_dds = true;                    ///< false: no DDS participant (lockstep to a file, tests)
  bool publish_can = true;                    ///< false: no CAN output
  std::uint64_t inject_tick_stall_at = 0;     ///< fault injection: tick N sleeps past the watchdog (0: never)
  std::int64_t inject_recorder_stall_ns = 0;  ///< fault injection: each recording waits this long before it is written
  /// Lockstep: a recording request (as SIGUSR1 makes one) just before each of these ticks.
  std::vector<std::uint64_t> record_requests_at;
  /// Lockstep: the sources' time of the first frame (a clip's meta.json
  /// can_log_start_ns); 0: the CAN log's first frame.
  std::int64_t lockstep_start_ns = 0;
  std::function<void(const TickReport&)> on_report;  ///< every published report (publisher thread)
};

class Daemon {
 public:
  /// Loads and checks everything. Throws ConfigError (or the loader's error,
  /// naming the file) on anything wrong.
  Daemon(const DaemonConfig& config, DaemonOptions options);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// The whole life in real time: start-up order, the periodic task until
  /// request_stop(), a final FAULT report, shutdown. Returns the exit code.
  int run();

  /// Lockstep: one tick per clip frame, until the clip ends or
  /// request_stop(). Returns the number of ticks.
  std::uint64_t run_lockstep();

  /// From a signal handler or any thread: async-signal-safe (atomic stores).
  void request_stop() noexcept;
  [[nodiscard]] bool stop_requested() const noexcept { return stop_requested_.load(std::memory_order_relaxed); }
  /// From a signal handler (SIGUSR1) or any thread: ask the recorder to keep
  /// the seconds around now. Async-signal-safe; nothing without a recorder.
  void request_recording() noexcept;
  /// From a signal handler: reopen the log at the publisher's next pass.
  void request_log_reopen() noexcept { reopen_log_requested_.store(true, std::memory_order_relaxed); }

  // ---- the pieces of run(), public for tests ----

  /// Publishes the warm-up report and health (the first DDS writes allocate),
  /// then starts the HAL threads (not in lockstep) and the publisher thread.
  void start();
  /// Steps the lockstep sources to frame `frame`; false when the clip has ended
  /// (no camera has a frame left; one that ended earlier goes stale).
  bool step_sources(std::uint64_t frame);
  /// The time of lockstep frame `frame` on the sources' clock.
  [[nodiscard]] std::int64_t lockstep_time_ns(std::uint64_t frame) const noexcept;
  /// One tick: what the periodic task runs. No allocation, lock, I/O or exception.
  void tick(const rt::Tick& tick, std::int64_t sensor_now_ns) noexcept;
  /// Stops every thread, then publishes the final report (FAULT, stopping).
  void stop();

  [[nodiscard]] const rt::PeriodicTask& task() const noexcept;
  [[nodiscard]] std::uint64_t reports_published() const noexcept;
  [[nodiscard]] std::uint64_t reports_dropped() const noexcept;
  /// Recordings written and dropped so far (0 and 0 without a recorder).
  [[nodiscard]] std::uint64_t recordings_written() const noexcept;
  [[nodiscard]] std::uint64_t recordings_dropped() const noexcept;

 private:
  void start_watchdog();

  struct Parts;
  std::unique_ptr<Parts> parts_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> reopen_log_requested_{false};
};

}  // namespace lsre::daemon
