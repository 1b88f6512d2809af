// How each of lsred's parts is opened from the config (see daemon_parts.hpp).
#include "daemon_parts.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "lsre/config/config_error.hpp"
#include "lsre/daemon/engine_choice.hpp"
#include "lsre/daemon/log.hpp"
#include "lsre/hal/dbc.hpp"
#include "lsre/hal/video_capture_source.hpp"
#include "lsre/models/sha256.hpp"

namespace lsre::daemon {
namespace {

constexpr const char* kReplayPrefix = "replay:";

bool is_replay(const std::string& source) { return source.rfind(kReplayPrefix, 0) == 0; }
std::string replay_path(const std::string& source) { return source.substr(std::string(kReplayPrefix).size()); }

/// The config's cameras in the model's view order; every model view needs one, and no other is allowed.
std::vector<CameraConfig> cameras_in_model_order(const DaemonConfig& config, const models::Model& model) {
  const std::vector<std::string>& views = model.metadata.architecture.views;
  std::vector<CameraConfig> ordered;
  for (const std::string& view : views) {
    const auto camera = std::find_if(config.cameras.begin(), config.cameras.end(),
                                     [&](const CameraConfig& entry) { return entry.view == view; });
    if (camera == config.cameras.end()) {
      throw config::ConfigError(config.file + ": cameras." + view + ": missing, and the model " + config.model.path +
                        " needs this view");
    }
    const double model_fov = model.metadata.horizontal_fov_deg[ordered.size()];
    if (camera->horizontal_fov_deg > 0.0 && std::abs(camera->horizontal_fov_deg - model_fov) > 0.5) {
      throw config::ConfigError(config.file + ": cameras." + view + ".horizontal_fov_deg: " +
                        std::to_string(camera->horizontal_fov_deg) + " degrees, but the model " + config.model.path +
                        " was trained for a " + std::to_string(model_fov) + "-degree " + view + " camera");
    }
    ordered.push_back(*camera);
  }
  for (const CameraConfig& camera : config.cameras) {
    if (std::find(views.begin(), views.end(), camera.view) == views.end()) {
      throw config::ConfigError(config.file + ": cameras." + camera.view + ": the model " + config.model.path +
                        " has no such view");
    }
  }
  if (ordered.size() > kViewCount) throw config::ConfigError(config.model.path + ": more than four views");
  return ordered;
}

/// The CPU engine's memory, and a warning when the kernel gave it no huge
/// pages: its rollout then runs about a third slower (see rt::FixedArena).

/// A replayed log without one frame would run the whole replay in FAULT:
/// refused at start-up, with the first line that could not be read.
[[noreturn]] void refuse_frameless_log(const DaemonConfig& config, const std::vector<hal::SkippedLine>& skipped) {
  std::string why = "the log is empty";
  if (!skipped.empty()) {
    why = std::to_string(skipped.size()) + " line(s), none a CAN frame; line " +
          std::to_string(skipped.front().line_number) + ": " + skipped.front().problem;
  }
  throw config::ConfigError(config.file + ": can.interface: " + replay_path(config.can.interface) + " has no CAN frame (" +
                    why + ")");
}

}  // namespace

/// Loads the model, checks its SHA-256 when the config gives one, applies the hysteresis overrides.
models::Model load_checked_model(const DaemonConfig& config, std::string& model_id) {
  const std::string hash = models::sha256_of_file(config.model.path);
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
      throw config::ConfigError(config.file + ": hysteresis: " + name + "_theta_low " + std::to_string(band.theta_low) +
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
        throw config::ConfigError(config.file + ": cameras." + camera.view + ": lockstep replay needs \"replay:<folder>\"");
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
    throw config::ConfigError(config.file + ": can.ego (with " + config.can.dbc + "): " + error.what());
  }
  for (const std::string& conversion : ego->conversions()) log(LogLevel::info, "ego " + conversion);
  if (is_replay(config.can.interface)) {
    can_replay = std::make_unique<hal::CandumpReplay>(replay_path(config.can.interface),
                                                      [this](const hal::CanFrame& frame) { on_can_frame(frame); });
    if (can_replay->finished()) refuse_frameless_log(config, can_replay->skipped());
  } else {
    if (options.lockstep) throw config::ConfigError(config.file + ": can.interface: lockstep replay needs \"replay:<log>\"");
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
    throw config::ConfigError(config.file + ": recorder.spool: " + error.what());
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

}  // namespace lsre::daemon
