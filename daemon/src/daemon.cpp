// Daemon (see daemon.hpp).
#include "lsre/daemon/daemon.hpp"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <optional>

#include "lsre/daemon/config_error.hpp"
#include "lsre/daemon/dds_link.hpp"
#include "lsre/daemon/engine_choice.hpp"
#include "lsre/daemon/fault_flags.hpp"
#include "lsre/daemon/log.hpp"
#include "lsre/daemon/monitor_tick.hpp"
#include "lsre/daemon/recorder.hpp"
#include "lsre/daemon/report_publisher.hpp"
#include "lsre/daemon/sensor_inputs.hpp"
#include "lsre/daemon/sha256.hpp"
#include "lsre/hal/camera_thread.hpp"
#include "lsre/hal/can_receiver.hpp"
#include "lsre/hal/candump_replay.hpp"
#include "lsre/hal/dbc.hpp"
#include "lsre/hal/ego_state.hpp"
#include "lsre/hal/image_directory_source.hpp"
#include "lsre/hal/video_capture_source.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/rt/process_setup.hpp"
#include "lsre/rt/watchdog.hpp"

namespace lsre::daemon {
namespace {

constexpr const char* kReplayPrefix = "replay:";
constexpr std::int64_t kPublisherStallNs = 2'000'000'000;

bool is_replay(const std::string& source) { return source.rfind(kReplayPrefix, 0) == 0; }
std::string replay_path(const std::string& source) { return source.substr(std::string(kReplayPrefix).size()); }

/// Loads the model, checks its SHA-256 when the config gives one, applies the hysteresis overrides.
models::Model load_checked_model(const DaemonConfig& config, std::string& model_id) {
  const std::string hash = sha256_of_file(config.model.path);
  if (!config.model.sha256.empty() && hash != config.model.sha256) {
    throw std::runtime_error(config.model.path + ": SHA-256 is " + hash + ", but model.sha256 in " + config.file +
                             " is " + config.model.sha256);
  }
  models::Model model = models::load_model(config.model.path);
  models::ModelMetadata& metadata = model.metadata;
  const DaemonConfig::Hysteresis& overrides = config.hysteresis;
  const auto apply = [&](const char* name, models::HysteresisBand& band, const std::optional<float>& low,
                         const std::optional<float>& high) {
    if (low) band.theta_low = *low;
    if (high) band.theta_high = *high;
    if (band.theta_low >= band.theta_high) {
      throw ConfigError(config.file + ": hysteresis: " + name + "_theta_low " + std::to_string(band.theta_low) +
                        " is not below " + name + "_theta_high " + std::to_string(band.theta_high) +
                        " (with the model's values)");
    }
  };
  apply("state", metadata.state_band, overrides.state_theta_low, overrides.state_theta_high);
  apply("warning", metadata.warning_band, overrides.warning_theta_low, overrides.warning_theta_high);
  if (overrides.state_window) metadata.state_window = *overrides.state_window;
  model_id = metadata.name + " sha256:" + hash.substr(0, 16);
  return model;
}

/// The config's cameras in the model's view order; every model view needs one, and no other is allowed.
std::vector<CameraConfig> cameras_in_model_order(const DaemonConfig& config, const models::Model& model) {
  const std::vector<std::string>& views = model.metadata.architecture.views;
  std::vector<CameraConfig> ordered;
  for (const std::string& view : views) {
    const auto camera = std::find_if(config.cameras.begin(), config.cameras.end(),
                                     [&](const CameraConfig& entry) { return entry.view == view; });
    if (camera == config.cameras.end()) {
      throw ConfigError(config.file + ": cameras." + view + ": missing, and the model " + config.model.path +
                        " needs this view");
    }
    const double model_fov = model.metadata.horizontal_fov_deg[ordered.size()];
    if (camera->horizontal_fov_deg > 0.0 && std::abs(camera->horizontal_fov_deg - model_fov) > 0.5) {
      throw ConfigError(config.file + ": cameras." + view + ".horizontal_fov_deg: " +
                        std::to_string(camera->horizontal_fov_deg) + " degrees, but the model " + config.model.path +
                        " was trained for a " + std::to_string(model_fov) + "-degree " + view + " camera");
    }
    ordered.push_back(*camera);
  }
  for (const CameraConfig& camera : config.cameras) {
    if (std::find(views.begin(), views.end(), camera.view) == views.end()) {
      throw ConfigError(config.file + ": cameras." + camera.view + ": the model " + config.model.path +
                        " has no such view");
    }
  }
  if (ordered.size() > kViewCount) throw ConfigError(config.model.path + ": more than four views");
  return ordered;
}

/// The CPU engine's memory, and a warning when the kernel gave it no huge
/// pages: its rollout then runs about a third slower (see rt::FixedArena).
void log_engine_memory(const models::CpuEngine& engine) {
  char line[160];
  const double mebibyte = 1 << 20;
  const std::size_t huge = engine.huge_page_bytes();
  std::snprintf(line, sizeof line, "cpu engine: %.1f MiB of weights and buffers, %.1f MiB of it on huge pages",
                static_cast<double>(engine.arena_bytes()) / mebibyte, static_cast<double>(huge) / mebibyte);
  log(LogLevel::info, line);
  if (huge == 0 && engine.arena_bytes() >= (std::size_t{2} << 20)) {  // smaller arenas are not advised
    log(LogLevel::warning,
        "cpu engine: no huge pages (is /sys/kernel/mm/transparent_hugepage/enabled 'never'?): "
        "the rollout runs about a third slower than on 'madvise' or 'always'");
  }
}

/// A replayed log without one frame would run the whole replay in FAULT:
/// refused at start-up, with the first line that could not be read.
[[noreturn]] void refuse_frameless_log(const DaemonConfig& config, const std::vector<hal::SkippedLine>& skipped) {
  std::string why = "the log is empty";
  if (!skipped.empty()) {
    why = std::to_string(skipped.size()) + " line(s), none a CAN frame; line " +
          std::to_string(skipped.front().line_number) + ": " + skipped.front().problem;
  }
  throw ConfigError(config.file + ": can.interface: " + replay_path(config.can.interface) + " has no CAN frame (" +
                    why + ")");
}

}  // namespace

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

void Daemon::Parts::open_cameras() {
  const std::vector<CameraConfig> ordered = cameras_in_model_order(config, model);
  for (const CameraConfig& camera : ordered) {
    if (is_replay(camera.source)) {
      auto source =
          std::make_unique<hal::ImageDirectorySource>(replay_path(camera.source), camera.width, camera.height);
      source->pace_at(camera.frames_per_second);
      lockstep_cameras.push_back(source.get());
      cameras.push_back(std::move(source));
    } else {
      if (options.lockstep) {
        throw ConfigError(config.file + ": cameras." + camera.view + ": lockstep replay needs \"replay:<folder>\"");
      }
      hal::VideoCaptureOptions capture;
      capture.device = camera.source;
      capture.width = camera.width;
      capture.height = camera.height;
      capture.frames_per_second = camera.frames_per_second;
      cameras.push_back(std::make_unique<hal::VideoCaptureSource>(capture));
    }
  }
  models::MonitorConfig monitor_config;
  for (const CameraConfig& camera : ordered) monitor_config.camera_sizes.push_back({camera.width, camera.height});
  const int side = model.metadata.architecture.image_size;
  const bool all_model_size = std::all_of(ordered.begin(), ordered.end(), [&](const CameraConfig& camera) {
    return camera.width == side && camera.height == side;
  });
  if (all_model_size) monitor_config.camera_sizes.clear();  // no resizing needed
  const int batch = 1 + static_cast<int>(monitor_config.counterfactual_plans.size());
  EngineChoice engine = choose_engine(config.model.engine, model, batch, config.file);
  monitor_config.accelerator = std::move(engine.accelerator);
  engine_note = std::move(engine.note);
  monitor = std::make_unique<models::Monitor>(model, monitor_config);
}

void Daemon::Parts::open_can() {
  const hal::DbcDatabase database = hal::load_dbc(config.can.dbc);
  for (const std::string& warning : database.warnings) log(LogLevel::warning, "DBC " + warning);
  try {
    ego = std::make_unique<hal::EgoStateDecoder>(database, config.can.ego);
  } catch (const hal::DbcError& error) {
    throw ConfigError(config.file + ": can.ego (with " + config.can.dbc + "): " + error.what());
  }
  for (const std::string& conversion : ego->conversions()) log(LogLevel::info, "ego " + conversion);
  if (is_replay(config.can.interface)) {
    can_replay = std::make_unique<hal::CandumpReplay>(replay_path(config.can.interface),
                                                      [this](const hal::CanFrame& frame) { on_can_frame(frame); });
    if (can_replay->finished()) refuse_frameless_log(config, can_replay->skipped());
  } else {
    if (options.lockstep) throw ConfigError(config.file + ": can.interface: lockstep replay needs \"replay:<log>\"");
    hal::CanReceiverOptions receiver;
    receiver.socket = {config.can.interface, ego->filters(), true, true};
    can_receiver =
        std::make_unique<hal::CanReceiver>(receiver, [this](const hal::CanFrame& frame) { on_can_frame(frame); });
  }
}

void Daemon::Parts::open_outputs() {
  if (options.publish_can && config.can_output.enabled) {
    std::string interface = config.can_output.interface;
    if (interface.empty() && !is_replay(config.can.interface)) interface = config.can.interface;
    if (interface.empty()) {
      log(LogLevel::info, "CAN output off: the CAN input is a replay and can_output.interface is empty");
    } else {
      can_output = std::make_unique<hal::SocketCan>(hal::SocketCanOptions{interface, {}, false, false});
    }
  }
  if (options.publish_dds) {
    DdsSettings settings;
    settings.domain = config.dds.domain;
    settings.risk_topic = config.dds.risk_topic;
    settings.health_topic = config.dds.health_topic;
    settings.cyclonedds_config = config.dds.cyclonedds_config;
    settings.risk_deadline_ns = config.tick.period_ns * 3 / 2;
    settings.risk_lease_ns = config.tick.period_ns * 3;
    if (config.recorder.enabled) settings.record_request_topic = config.recorder.request_topic;
    dds = std::make_unique<DdsPublisher>(settings);
  }
  PublisherOutputs outputs;
  outputs.dds = dds.get();
  outputs.can = can_output.get();
  outputs.can_id = config.can_output.id;
  outputs.can_data_id = config.can_output.data_id;
  outputs.can_send_timeout_ns = config.can_output.send_timeout_ns;
  outputs.on_report = options.on_report;
  publisher = std::make_unique<ReportPublisher>(outputs, config.tick.period_ns,
                                                [this](const TickReport& last) { return health(last); });
}

void Daemon::Parts::open_recorder() {
  const DaemonConfig::Recorder& wanted = config.recorder;
  if (!wanted.enabled) return;
  RecorderSettings settings;
  settings.spool = wanted.spool;
  settings.spool_limit_bytes = wanted.spool_limit_bytes;
  settings.before_s = wanted.before_s;
  settings.after_s = wanted.after_s;
  settings.tick_period_ns = config.tick.period_ns;
  const double ticks_per_second = 1e9 / static_cast<double>(config.tick.period_ns);
  const auto ticks = [&](double seconds) { return static_cast<int>(std::lround(seconds * ticks_per_second)); };
  settings.triggers.on_unsafe = wanted.on_unsafe;
  settings.triggers.on_fault = wanted.on_fault;
  settings.triggers.caution_ticks = ticks(wanted.caution_s);
  settings.triggers.disagreement_ticks = ticks(wanted.disagreement_s);
  settings.triggers.near_zero_margin = static_cast<float>(wanted.near_zero_margin);
  settings.triggers.near_zero_ticks = ticks(wanted.near_zero_s);
  // A camera's field of view: the config's, else the model's rig (lsred checks the two agree when both are given).
  const std::vector<CameraConfig> ordered = cameras_in_model_order(config, model);
  for (std::size_t view = 0; view < ordered.size(); ++view) {
    const CameraConfig& camera = ordered[view];
    const double fov =
        camera.horizontal_fov_deg > 0.0 ? camera.horizontal_fov_deg : model.metadata.horizontal_fov_deg[view];
    settings.views.push_back({camera.view, camera.width, camera.height, camera.frames_per_second, fov});
  }
  settings.model_id = model_id;
  settings.can_interface = is_replay(config.can.interface) ? "can0" : config.can.interface;
  if (dds) settings.take_request = [this](std::string& reason) { return dds->take_record_request(reason); };
  settings.inject_write_stall_ns = options.inject_recorder_stall_ns;
  try {
    recorder = std::make_unique<Recorder>(std::move(settings));
  } catch (const std::runtime_error& error) {
    throw ConfigError(config.file + ": recorder.spool: " + error.what());
  }
  for (std::size_t view = 0; view < cameras.size(); ++view)
    cameras[view]->keep_frames_in(&recorder->frame_history(view));
  char line[128];
  std::snprintf(line, sizeof line, ", %g s before and %g s after each trigger, %.1f MiB of history", wanted.before_s,
                wanted.after_s, static_cast<double>(recorder->memory_bytes()) / (1 << 20));
  log(LogLevel::info, "recorder: on, " + wanted.spool + line);
}

HealthReport Daemon::Parts::health(const TickReport& last) const {
  HealthReport report;
  report.stamp_ns = rt::realtime_now_ns();
  const rt::PeriodicTaskCounters counters = task->counters();
  report.ticks = counters.ticks;
  report.deadline_misses = counters.deadline_misses;
  report.overruns = counters.overruns;
  const rt::LatencySummary compute = task->compute_time().summary();
  report.latency_median_ms = static_cast<float>(compute.median_ns) / 1e6F;
  report.latency_p99_ms = static_cast<float>(compute.p99_ns) / 1e6F;
  report.latency_max_ms = static_cast<float>(compute.max_ns) / 1e6F;
  report.camera_age_ms = last.camera_age_ms;
  report.camera_faults = last.camera_faults;
  report.ego_age_ms = last.ego_age_ms;
  report.fault_flags = last.faults;
  if (can_receiver) {
    const hal::CanBusHealth& bus = can_receiver->health();
    report.can_frames = bus.frames.load(std::memory_order_relaxed);
    report.can_error_frames = bus.error_frames.load(std::memory_order_relaxed);
    report.can_bus_off_events = bus.bus_off_events.load(std::memory_order_relaxed);
    report.can_dropped_frames = bus.dropped_frames.load(std::memory_order_relaxed);
    report.can_reconnects = bus.reconnects.load(std::memory_order_relaxed);
  }
  report.rollouts_cut_short = rollouts_cut_short.load(std::memory_order_relaxed);
  report.watchdog_tripped = watchdog != nullptr && watchdog->any_stalled();
  if (recorder) {
    report.recordings_written = recorder->counters().written.load(std::memory_order_relaxed);
    report.recordings_dropped = recorder->counters().dropped.load(std::memory_order_relaxed);
  }
  report.model_id = model_id;
  report.engine = std::string(monitor->engine_name());
  return report;
}

Daemon::Daemon(const DaemonConfig& config, DaemonOptions options) : parts_(std::make_unique<Parts>()) {
  Parts& parts = *parts_;
  parts.config = config;
  parts.options = std::move(options);
  set_log_level(log_level_named(config.logging.level));
  parts.model = load_checked_model(config, parts.model_id);
  const models::ModelArchitecture& architecture = parts.model.metadata.architecture;
  if (architecture.ego_dim != 4 || architecture.action_dim != 2) {
    throw ConfigError(config.model.path + ": the model takes " + std::to_string(architecture.ego_dim) +
                      " ego values and " + std::to_string(architecture.action_dim) +
                      " action values; lsred supplies 4 (speed, acceleration, yaw rate, steering) and 2 (commands)");
  }
  parts.open_cameras();
  parts.open_can();
  parts.open_outputs();
  parts.open_recorder();

  SensorSources sources;
  for (auto& camera : parts.cameras) sources.cameras.push_back(&camera->frames());
  sources.ego = &parts.ego->state();
  sources.can_bus = parts.can_receiver ? &parts.can_receiver->health() : nullptr;
  parts.inputs = std::make_unique<SensorInputs>(sources, config.camera_health, config.can.timeout_ns);
  parts.monitor_tick = std::make_unique<MonitorTick>(*parts.monitor, *parts.inputs);
  parts.task = std::make_unique<rt::PeriodicTask>(rt::PeriodicTaskConfig{config.tick.period_ns, config.tick.budget_ns});
  if (parts.can_replay) parts.lockstep_start_ns = parts.can_replay->first_log_time_ns();
  if (parts.options.lockstep_start_ns != 0) parts.lockstep_start_ns = parts.options.lockstep_start_ns;
  if (!parts.engine_note.empty()) log(LogLevel::info, parts.engine_note);
  if (parts.monitor->engine_name() == "cpu") log_engine_memory(parts.monitor->engine());
  log(LogLevel::info, "model " + parts.model_id + ", " + std::to_string(parts.cameras.size()) + " cameras, CAN " +
                          config.can.interface);
}

Daemon::~Daemon() {
  try {
    stop();
  } catch (...) {  // a destructor must not throw; stop() logs what failed
  }
}

void Daemon::request_stop() noexcept {
  stop_requested_.store(true, std::memory_order_relaxed);
  if (parts_->task) parts_->task->request_stop();
}

void Daemon::request_recording() noexcept {
  if (parts_->recorder) parts_->recorder->request();
}

void Daemon::start() {
  Parts& parts = *parts_;
  // Warm-up: the first DDS writes allocate; they happen here, not on the tick.
  TickReport starting;
  starting.stamp_ns = rt::realtime_now_ns();
  starting.faults = kFaultNotRunning;
  starting.margin = starting.value = std::numeric_limits<float>::quiet_NaN();
  parts.publisher->publish(starting);
  parts.publisher->publish_health();

  parts.started = true;  // before any thread exists: stop() joins whatever was started if a later step throws
  const bool watchdog_systemd = parts.config.watchdog.systemd && !parts.options.lockstep;
  std::uint64_t watchdog_usec = 0;
  if (watchdog_systemd && sd_watchdog_enabled(0, &watchdog_usec) > 0) {
    parts.keep_alive_interval_ns = static_cast<std::int64_t>(watchdog_usec) * 1000 / 3;  // three pings a period
  }
  parts.watchdog = std::make_unique<rt::Watchdog>(
      rt::WatchdogConfig{},
      [this](std::string_view task, rt::WatchdogEvent event) {
        const bool stalled = event == rt::WatchdogEvent::stalled;
        if (task == "tick") parts_->publisher->set_tick_stalled(stalled);
        log(stalled ? LogLevel::error : LogLevel::warning,
            std::string("watchdog: the ") + std::string(task) + (stalled ? " thread has stalled" : " thread is back"));
      },
      [this] {
        Parts& p = *parts_;
        if (p.keep_alive_interval_ns == 0) return;
        const std::int64_t now = rt::monotonic_now_ns();
        if (now - p.last_keep_alive_ns < p.keep_alive_interval_ns) return;
        sd_notify(0, "WATCHDOG=1");
        p.last_keep_alive_ns = now;
      });
  // Lockstep runs as fast as it can: no tick deadline to watch.
  const std::int64_t tick_timeout = parts.options.lockstep ? 3'600'000'000'000 : parts.config.watchdog.stall_after_ns;
  parts.tick_heartbeat = &parts.watchdog->register_task("tick", tick_timeout);
  parts.publisher_heartbeat = &parts.watchdog->register_task("publisher", kPublisherStallNs);

  if (!parts.options.lockstep) {
    for (auto& camera : parts.cameras) parts.camera_threads.push_back(std::make_unique<hal::CameraThread>(*camera));
    if (parts.can_receiver) {
      parts.can_thread = std::thread([&parts] { parts.can_receiver->run(); });
    } else {
      parts.can_thread = std::thread([&parts] { parts.can_replay->run(parts.can_replay_stop); });
    }
  }
  if (parts.recorder && !parts.options.lockstep) {
    parts.recorder_thread = std::thread([&parts] { parts.recorder->run(parts.recorder_stop); });
  }
  parts.publisher_thread = std::thread([this] {
    parts_->publisher->run(parts_->publisher_stop, parts_->publisher_heartbeat, [this] {
      if (reopen_log_requested_.exchange(false, std::memory_order_relaxed)) reopen_log();
    });
  });
}

void Daemon::start_watchdog() {
  // Only now: start-up (memory locking, pre-faulting) takes longer than a tick may.
  parts_->tick_heartbeat->beat();
  parts_->watchdog->start();
}

void Daemon::tick(const rt::Tick& tick, std::int64_t sensor_now_ns) noexcept {
  Parts& parts = *parts_;
  parts.tick_heartbeat->beat();
  if (parts.options.inject_tick_stall_at != 0 && tick.index == parts.options.inject_tick_stall_at) {
    rt::sleep_until_ns(rt::monotonic_now_ns() + parts.config.watchdog.stall_after_ns * 2);  // fault injection
  }
  const std::int64_t lockstep_budget = parts.options.lockstep_rollout_budget_ns;
  const std::int64_t deadline =
      parts.options.lockstep ? (lockstep_budget > 0 ? tick.start_ns + lockstep_budget : 0) : tick.budget_end_ns;
  const std::int64_t inputs_taken_ns = rt::realtime_now_ns();
  TickReport report = parts.monitor_tick->run(tick.index + 1, sensor_now_ns, deadline);
  report.stamp_ns = inputs_taken_ns;
  report.latency_us =
      static_cast<std::uint32_t>(std::max<std::int64_t>(0, rt::monotonic_now_ns() - tick.start_ns) / 1000);
  const std::uint64_t misses = parts.task->counters().deadline_misses;
  report.deadline_misses = misses;
  report.deadline_missed = misses != parts.last_deadline_misses;
  parts.last_deadline_misses = misses;
  parts.last_tick = tick.index + 1;
  if (report.rollout_cut_short) parts.rollouts_cut_short.fetch_add(1, std::memory_order_relaxed);
  if (parts.recorder) {
    RecorderTick kept;
    kept.report = report;
    kept.sensor_ns = sensor_now_ns;
    kept.frame_sequence = parts.monitor_tick->last_inputs().camera_sequence;
    parts.recorder->on_tick(kept);
  }
  if (!parts.publisher->ring().try_push(report)) {
    parts.publisher->counters().ring_full.fetch_add(1, std::memory_order_relaxed);
  }
  parts.tick_heartbeat->beat();
}

std::int64_t Daemon::lockstep_time_ns(std::uint64_t frame) const noexcept {
  const double fps = parts_->config.cameras.empty() ? 10.0 : parts_->config.cameras.front().frames_per_second;
  return parts_->lockstep_start_ns + static_cast<std::int64_t>(std::llround(static_cast<double>(frame) * 1e9 / fps));
}

bool Daemon::step_sources(std::uint64_t frame) {
  Parts& parts = *parts_;
  const std::int64_t time = lockstep_time_ns(frame);
  // A camera whose recording ends first is a camera that stopped delivering:
  // its last frame ages into a stale fault while the others go on, as it
  // would on the vehicle. The clip ends when no camera has a frame left.
  bool any_frame = false;
  for (hal::ImageDirectorySource* camera : parts.lockstep_cameras) any_frame = camera->next(time) || any_frame;
  if (!any_frame) return false;
  parts.can_replay->advance_to(time);
  return true;
}

std::uint64_t Daemon::run_lockstep() {
  start();
  start_watchdog();
  std::uint64_t frame = 0;
  for (; !stop_requested_.load(std::memory_order_relaxed) && step_sources(frame); ++frame) {
    // Lockstep hands over every report: wait for room rather than drop one.
    while (parts_->publisher->ring().size_approx() >= ReportPublisher::Ring::capacity()) {
      rt::sleep_until_ns(rt::monotonic_now_ns() + 200'000);
    }
    const std::vector<std::uint64_t>& requests = parts_->options.record_requests_at;
    if (std::find(requests.begin(), requests.end(), frame + 1) != requests.end()) request_recording();
    rt::Tick lockstep_tick;
    lockstep_tick.index = frame;
    lockstep_tick.start_ns = rt::monotonic_now_ns();
    lockstep_tick.release_ns = lockstep_tick.start_ns;
    tick(lockstep_tick, lockstep_time_ns(frame));
    // Lockstep records every window: the recorder works between the ticks.
    if (parts_->recorder) parts_->recorder->poll();
  }
  stop();
  return frame;
}

int Daemon::run() {
  Parts& parts = *parts_;
  start();
  rt::setup::ProcessSetupConfig process;
  process.lock_memory = parts.config.realtime.lock_memory;
  process.heap_reserve_bytes = parts.config.realtime.heap_reserve_bytes;
  std::vector<rt::setup::SetupStep> steps = rt::setup::prepare_process(process);
  // Before the tick thread takes SCHED_FIFO and its CPU: threads inherit both,
  // and a watchdog on the tick's CPU below its priority could not see it stall.
  start_watchdog();
  rt::setup::ThreadSetupConfig thread;
  thread.fifo_priority = parts.config.realtime.tick_priority;
  if (parts.config.realtime.tick_cpu >= 0) thread.cpus = {parts.config.realtime.tick_cpu};
  for (rt::setup::SetupStep& step : rt::setup::configure_current_thread(thread)) steps.push_back(std::move(step));
  bool all_ok = true;
  for (const rt::setup::SetupStep& step : steps) {
    if (step.ok) continue;
    all_ok = false;
    log(parts.config.realtime.require ? LogLevel::error : LogLevel::warning, step.name + ": " + step.detail);
  }
  if (!all_ok && parts.config.realtime.require) {
    log(LogLevel::error, "realtime.require = true in " + parts.config.file + ": stopping");
    stop();
    return 3;
  }
  sd_notify(0, "READY=1\nSTATUS=monitoring");
  log(LogLevel::info, "ready: " + std::to_string(parts.config.tick.period_ns / 1'000'000) + " ms period, " +
                          std::to_string(parts.config.tick.budget_ns / 1'000'000) + " ms budget");
  if (!stop_requested_.load(std::memory_order_relaxed)) {
    parts.task->run([this](const rt::Tick& tick) noexcept { this->tick(tick, tick.start_ns); });
  }
  sd_notify(0, "STOPPING=1");
  stop();
  const rt::PeriodicTaskCounters counters = parts.task->counters();
  const rt::LatencySummary compute = parts.task->compute_time().summary();
  const rt::LatencySummary jitter = parts.task->start_jitter().summary();
  char summary[256];
  std::snprintf(summary, sizeof(summary),
                "stopped after %llu ticks: %llu deadline misses, %llu overruns; tick compute median %.3f ms, p99 "
                "%.3f ms, max %.3f ms; start jitter p99 %.3f ms, max %.3f ms",
                static_cast<unsigned long long>(counters.ticks),
                static_cast<unsigned long long>(counters.deadline_misses),
                static_cast<unsigned long long>(counters.overruns), static_cast<double>(compute.median_ns) / 1e6,
                static_cast<double>(compute.p99_ns) / 1e6, static_cast<double>(compute.max_ns) / 1e6,
                static_cast<double>(jitter.p99_ns) / 1e6, static_cast<double>(jitter.max_ns) / 1e6);
  log(LogLevel::info, summary);
  const PublisherCounters& published = parts.publisher->counters();
  const std::uint64_t dds_failures = published.dds_failures.load(), can_failures = published.can_failures.load(),
                      ring_full = published.ring_full.load(), stall_reports = published.stall_reports.load();
  if (dds_failures + can_failures + ring_full + stall_reports > 0) {
    log(LogLevel::warning, "publishing: " + std::to_string(dds_failures) + " DDS writes and " +
                               std::to_string(can_failures) + " CAN frames failed, " + std::to_string(ring_full) +
                               " reports dropped (ring full), " + std::to_string(stall_reports) +
                               " FAULT reports for a stalled tick");
  }
  return 0;
}

void Daemon::stop() {
  Parts& parts = *parts_;
  if (!parts.started) return;
  parts.started = false;
  if (parts.watchdog) parts.watchdog->stop();
  // The publisher first, then the last word at once, before the HAL threads
  // (a camera blocked in its driver must not delay it past systemd's stop timeout).
  parts.publisher_stop.store(true, std::memory_order_relaxed);
  if (parts.publisher_thread.joinable()) parts.publisher_thread.join();
  TickReport stopping;
  stopping.stamp_ns = rt::realtime_now_ns();
  stopping.tick = parts.last_tick + 1;
  stopping.faults = kFaultNotRunning;
  stopping.margin = stopping.value = std::numeric_limits<float>::quiet_NaN();
  parts.publisher->publish(stopping);
  for (auto& thread : parts.camera_threads) thread->stop();
  parts.camera_threads.clear();
  if (parts.can_receiver) parts.can_receiver->request_stop();
  parts.can_replay_stop.store(true, std::memory_order_relaxed);
  if (parts.can_thread.joinable()) parts.can_thread.join();
  // Last: the recording under way is written with what the histories hold.
  if (parts.recorder_thread.joinable()) {
    parts.recorder_stop.store(true, std::memory_order_relaxed);
    parts.recorder_thread.join();
  } else if (parts.recorder) {
    parts.recorder->finish();
  }
}

const rt::PeriodicTask& Daemon::task() const noexcept { return *parts_->task; }
std::uint64_t Daemon::reports_published() const noexcept {
  return parts_->publisher->counters().reports.load(std::memory_order_relaxed);
}
std::uint64_t Daemon::reports_dropped() const noexcept {
  return parts_->publisher->counters().ring_full.load(std::memory_order_relaxed);
}
std::uint64_t Daemon::recordings_written() const noexcept {
  return parts_->recorder ? parts_->recorder->counters().written.load(std::memory_order_relaxed) : 0;
}
std::uint64_t Daemon::recordings_dropped() const noexcept {
  return parts_->recorder ? parts_->recorder->counters().dropped.load(std::memory_order_relaxed) : 0;
}

}  // namespace lsre::daemon
