// DaemonConfig: everything lsred.toml sets (config/lsred.toml documents each
// key in place). Loading is strict: an unknown key, a wrong type or a value
// out of range is a ConfigError naming file, line, column and key, and stops
// start-up. Checks that need other files (the model, the DBC) happen when the
// daemon opens them, with errors of the same form.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "lsre/hal/camera_health.hpp"
#include "lsre/hal/ego_state.hpp"

namespace lsre::daemon {

struct CameraConfig {
  std::string view;    ///< the model's view name: front, left, right, rear
  std::string source;  ///< "/dev/video0", "0", a GStreamer pipeline, a file or URL, or "replay:<folder>"
  int width = 0;
  int height = 0;
  double frames_per_second = 10.0;
  /// The camera's horizontal field of view in degrees; when given, it must be
  /// the model's (the rig it was trained for). 0: not checked.
  double horizontal_fov_deg = 0.0;
};

struct DaemonConfig {
  std::string file;  ///< where it was read from (errors name it)

  struct Model {
    std::string path;
    std::string sha256;  ///< lower-case hex; empty: not checked
    std::string engine = "auto";
  } model;

  std::vector<CameraConfig> cameras;  ///< one per view, in file order
  hal::CameraHealthLimits camera_health;

  struct Can {
    std::string interface = "can0";  ///< or "replay:<candump log>"
    std::string dbc;
    std::int64_t timeout_ns = 200'000'000;  ///< an ego quantity older than this is stale
    std::vector<hal::EgoSignalMapping> ego;
  } can;

  struct CanOutput {
    bool enabled = true;
    std::string interface;  ///< empty: the input interface
    std::uint32_t id = 0x3A0;
    std::uint16_t data_id = 0x1A0;
    std::int64_t send_timeout_ns = 2'000'000;
  } can_output;

  struct Tick {
    std::int64_t period_ns = 100'000'000;
    std::int64_t budget_ns = 20'000'000;  ///< the rollout is cut short to end by then
  } tick;

  struct Realtime {
    bool require = false;  ///< true: missing rights are an error, not a warning
    bool lock_memory = true;
    int tick_priority = 50;  ///< SCHED_FIFO; 0: leave the scheduler alone
    int tick_cpu = -1;       ///< -1: no affinity
    std::size_t heap_reserve_bytes = 64U << 20;
  } realtime;

  /// Overrides of the model file's calibrated bands; unset: the model's.
  struct Hysteresis {
    std::optional<float> state_theta_low, state_theta_high;      ///< the risk state's band (on g_t averaged)
    std::optional<int> state_window;                             ///< ticks of g_t averaged for the state
    std::optional<float> warning_theta_low, warning_theta_high;  ///< the early warning's band (on V_t)
  } hysteresis;

  struct Dds {
    std::uint32_t domain = 0;
    std::string risk_topic = "rt/lsre/semantic_risk";
    std::string health_topic = "rt/lsre/health";
    std::string cyclonedds_config;  ///< a CYCLONEDDS_URI value; empty: Cyclone's own defaults
  } dds;

  struct Watchdog {
    std::int64_t stall_after_ns = 300'000'000;
    bool systemd = true;  ///< send WATCHDOG=1 to systemd while the tick is healthy
  } watchdog;

  /// lsred's recorder: the seconds around each trigger, written as clips (recorder.hpp).
  struct Recorder {
    bool enabled = false;
    std::string spool = "/var/lib/lsre/recordings";
    std::uint64_t spool_limit_bytes = 2ULL << 30;
    double before_s = 10.0;
    double after_s = 5.0;
    bool on_unsafe = true;
    bool on_fault = true;
    double caution_s = 3.0;       ///< 0: off
    double disagreement_s = 2.0;  ///< 0: off
    double near_zero_margin = 0.05;
    double near_zero_s = 3.0;  ///< 0: off
    std::string request_topic = "rt/lsre/record_request";
  } recorder;

  struct Logging {
    std::string level = "info";
  } logging;
};

/// Reads and checks a config file. Throws ConfigError.
[[nodiscard]] DaemonConfig load_daemon_config(const std::string& path);

/// Parses config text; `file` names it in errors. Throws ConfigError.
[[nodiscard]] DaemonConfig parse_daemon_config(std::string_view text, const std::string& file);

}  // namespace lsre::daemon
