// Daemon::Parts: everything lsred is made of, and how each part is opened
// from the config (daemon_parts.cpp). Private to daemon/src: daemon.cpp runs
// the parts (start, tick, run, stop); this file and its .cpp build them.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "lsre/daemon/daemon.hpp"
#include "lsre/daemon/dds_link.hpp"
#include "lsre/daemon/monitor_tick.hpp"
#include "lsre/daemon/recorder.hpp"
#include "lsre/daemon/report_publisher.hpp"
#include "lsre/daemon/sensor_inputs.hpp"
#include "lsre/hal/camera_thread.hpp"
#include "lsre/hal/can_receiver.hpp"
#include "lsre/hal/candump_replay.hpp"
#include "lsre/hal/ego_state.hpp"
#include "lsre/hal/image_directory_source.hpp"
#include "lsre/hal/socketcan.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/models/monitor.hpp"
#include "lsre/rt/periodic_task.hpp"
#include "lsre/rt/watchdog.hpp"

namespace lsre::daemon {

struct Daemon::Parts {
  DaemonConfig config;
  DaemonOptions options;
  std::string model_id;
  models::Model model;
  std::unique_ptr<models::Monitor> monitor;
  std::string engine_note;  ///< why model.engine = auto took the CPU engine

  std::vector<std::unique_ptr<hal::CameraSource>> cameras;  // model view order
  std::vector<hal::ImageDirectorySource*> lockstep_cameras;
  std::vector<std::unique_ptr<hal::CameraThread>> camera_threads;

  std::unique_ptr<hal::EgoStateDecoder> ego;
  std::unique_ptr<hal::CanReceiver> can_receiver;
  std::unique_ptr<hal::CandumpReplay> can_replay;
  std::thread can_thread;
  std::atomic<bool> can_replay_stop{false};

  std::unique_ptr<hal::SocketCan> can_output;
  std::unique_ptr<DdsPublisher> dds;
  std::unique_ptr<ReportPublisher> publisher;
  std::thread publisher_thread;
  std::atomic<bool> publisher_stop{false};

  std::unique_ptr<Recorder> recorder;  // null: recording is off
  std::thread recorder_thread;
  std::atomic<bool> recorder_stop{false};

  std::unique_ptr<SensorInputs> inputs;
  std::unique_ptr<MonitorTick> monitor_tick;
  std::unique_ptr<rt::PeriodicTask> task;
  std::unique_ptr<rt::Watchdog> watchdog;
  rt::Heartbeat* tick_heartbeat = nullptr;
  rt::Heartbeat* publisher_heartbeat = nullptr;
  std::int64_t last_keep_alive_ns = 0;
  std::int64_t keep_alive_interval_ns = 0;  // 0: systemd's watchdog is off

  std::uint64_t last_deadline_misses = 0;
  std::uint64_t last_tick = 0;
  std::atomic<std::uint64_t> rollouts_cut_short{0};
  std::int64_t lockstep_start_ns = 0;
  bool started = false;

  void open_cameras();
  void open_can();
  /// The CAN thread: the ego state's decoder, and the recorder's history.
  void on_can_frame(const hal::CanFrame& frame) noexcept {
    ego->on_frame(frame);
    if (recorder) recorder->on_can_frame(frame);
  }
  void open_outputs();
  void open_recorder();
  HealthReport health(const TickReport& last) const;
};

/// Loads the model, checks its SHA-256 when the config gives one, applies the
/// hysteresis overrides; `model_id` is its name and the hash's first 16 digits.
models::Model load_checked_model(const DaemonConfig& config, std::string& model_id);

/// Logs the CPU engine's arena and how much of it is on huge pages.
void log_engine_memory(const models::CpuEngine& engine);

}  // namespace lsre::daemon
