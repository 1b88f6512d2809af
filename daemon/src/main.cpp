// lsred: the on-vehicle semantic-risk monitor (daemon/README.md). Reads its
// config, checks everything, and runs the 100 ms monitor until SIGTERM or
// SIGINT; or replays a clip, in real time or in lockstep.
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "lsre/config/config_error.hpp"
#include "lsre/daemon/daemon.hpp"
#include "lsre/daemon/daemon_config.hpp"
#include "lsre/daemon/log.hpp"

namespace {

using lsre::daemon::Daemon;

constexpr int kExitRuntimeError = 1;
constexpr int kExitBadConfig = 2;

constexpr int kExitInterrupted = 4;

std::atomic<Daemon*> running_daemon{nullptr};

extern "C" void on_stop_signal(int) {
  if (Daemon* daemon = running_daemon.load(); daemon != nullptr) daemon->request_stop();  // atomic stores only
}

extern "C" void on_record_request(int) {
  if (Daemon* daemon = running_daemon.load(); daemon != nullptr) daemon->request_recording();  // an atomic increment
}

extern "C" void on_hangup(int) {
  if (Daemon* daemon = running_daemon.load(); daemon != nullptr) daemon->request_log_reopen();
}

/// Clears running_daemon however the scope is left.
struct RunningDaemon {
  explicit RunningDaemon(Daemon& daemon) { running_daemon.store(&daemon); }
  ~RunningDaemon() { running_daemon.store(nullptr); }
};

void install_signal_handlers() {
  struct sigaction action {};
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // other threads' system calls do not fail with EINTR
  action.sa_handler = on_stop_signal;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  action.sa_handler = on_hangup;
  sigaction(SIGHUP, &action, nullptr);
  action.sa_handler = on_record_request;
  sigaction(SIGUSR1, &action, nullptr);
}

/// --replay: every camera and the CAN input come from the clip's folders.
void replay_clip(lsre::daemon::DaemonConfig& config, const std::string& clip) {
  for (lsre::daemon::CameraConfig& camera : config.cameras) camera.source = "replay:" + clip + "/cam/" + camera.view;
  config.can.interface = "replay:" + clip + "/can.log";
}

/// A clip's frame 0 on its CAN log's clock (meta.json's can_log_start_ns),
/// or 0 when the clip has no meta.json: then the log's first frame is frame 0.
std::int64_t clip_start_ns(const std::string& clip) {
  const std::filesystem::path path = std::filesystem::path(clip) / "meta.json";
  std::ifstream file(path);
  if (!file) return 0;
  try {
    const nlohmann::json meta = nlohmann::json::parse(file);
    const auto start = meta.find("can_log_start_ns");
    if (start == meta.end()) return 0;
    if (!start->is_number_integer()) throw std::runtime_error("can_log_start_ns is not a whole number");
    return start->get<std::int64_t>();
  } catch (const std::exception& error) {
    throw std::runtime_error(path.string() + ": " + error.what());
  }
}

/// --output: one CSV line per report, floats with all their digits (round trip exact).
std::function<void(const lsre::daemon::TickReport&)> csv_writer(const std::string& path) {
  std::shared_ptr<std::FILE> file(std::fopen(path.c_str(), "w"), [](std::FILE* f) {
    if (f != nullptr) std::fclose(f);
  });
  if (!file) throw std::runtime_error(path + ": cannot create the report file");
  std::fputs("tick,state,early_warning,margin,value,risk,faults,rollout_steps,rollout_cut_short\n", file.get());
  return [file](const lsre::daemon::TickReport& report) {
    std::fprintf(file.get(), "%llu,%d,%d,%.9g,%.9g,%.9g,%u,%u,%d\n", static_cast<unsigned long long>(report.tick),
                 static_cast<int>(report.state), report.early_warning ? 1 : 0, static_cast<double>(report.margin),
                 static_cast<double>(report.value), static_cast<double>(report.risk), report.faults,
                 report.rollout_steps, report.rollout_cut_short ? 1 : 0);
  };
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lsred: on-vehicle semantic-risk monitor (LSRE). Publishes risk over DDS and CAN every tick."};
  std::string config_path = LSRED_DEFAULT_CONFIG;
  bool check_only = false;
  std::string clip;
  bool lockstep = false;
  std::string output;
  bool no_dds = false;
  std::uint64_t stall_at = 0;
  std::string recordings;
  app.add_option("--config", config_path, "Configuration file")->capture_default_str();
  app.add_flag("--check-config", check_only, "Load and check the configuration and the files it names, then exit");
  app.add_option("--replay", clip, "Replay a clip folder (cam/<view>/, can.log) instead of cameras and CAN");
  app.add_flag("--lockstep", lockstep, "With --replay: tick once per frame, as fast as possible, no deadlines")
      ->needs("--replay");
  app.add_option("--output", output, "With --lockstep: write every report to this CSV file")->needs("--lockstep");
  app.add_flag("--no-dds", no_dds, "Do not create a DDS participant");
  app.add_option("--recordings", recordings,
                 "Write the recorder's clips into this folder (overrides [recorder] spool)");
  app.add_option("--inject-tick-stall-at", stall_at,
                 "Fault injection for tests: tick N sleeps for twice watchdog.stall_after_ms")
      ->group("Fault injection");
  CLI11_PARSE(app, argc, argv);
  lsre::daemon::remember_log_target();

  try {
    lsre::daemon::DaemonConfig config = lsre::daemon::load_daemon_config(config_path);
    if (!clip.empty()) replay_clip(config, clip);
    if (!recordings.empty()) config.recorder.spool = recordings;
    lsre::daemon::DaemonOptions options;
    options.lockstep = lockstep;
    options.publish_dds = !no_dds;
    options.inject_tick_stall_at = stall_at;
    if (lockstep) options.lockstep_start_ns = clip_start_ns(clip);
    if (!output.empty()) options.on_report = csv_writer(output);
    Daemon daemon(config, options);
    if (check_only) {
      std::printf("%s: configuration and the files it names are valid\n", config_path.c_str());
      return 0;
    }
    const RunningDaemon running(daemon);
    install_signal_handlers();
    if (lockstep) {
      const std::uint64_t ticks = daemon.run_lockstep();
      if (daemon.stop_requested()) {
        lsre::daemon::log(lsre::daemon::LogLevel::warning,
                          "lockstep replay interrupted after " + std::to_string(ticks) + " ticks: incomplete");
        return kExitInterrupted;
      }
      lsre::daemon::log(lsre::daemon::LogLevel::info, "lockstep replay: " + std::to_string(ticks) + " ticks");
      return 0;
    }
    return daemon.run();
  } catch (const lsre::config::ConfigError& error) {
    lsre::daemon::log(lsre::daemon::LogLevel::error, error.what());
    return kExitBadConfig;
  } catch (const std::exception& error) {
    // Model, DBC and camera loaders name their file and problem themselves.
    lsre::daemon::log(lsre::daemon::LogLevel::error, error.what());
    return kExitRuntimeError;
  }
}
