// `lsre monitor` (see monitor.hpp).
#include "monitor.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <memory>
#include <string>

#include "can_monitor.hpp"
#include "lsre/daemon/dds_link.hpp"

namespace lsre::tools {
namespace {

struct MonitorOptions {
  std::uint32_t domain = 0;
  std::string cyclonedds_config;
  std::string risk_topic = "rt/lsre/semantic_risk";
  std::string health_topic = "rt/lsre/health";
  bool once = false;
  double timeout_s = 10.0;
  double seconds = 0.0;           // 0: until Ctrl-C
  int period_ms = 100;            // lsred.toml tick.period_ms: the QoS this reader asks for follows it
  std::string request_recording;  // non-empty: send this request to lsred's recorder and exit
  std::string request_topic = "rt/lsre/record_request";
  std::string can_interface;  // non-empty: watch the risk frame on CAN instead of DDS
  std::uint32_t can_id = daemon::kDefaultRiskFrameId;
  std::uint16_t data_id = daemon::kDefaultRiskFrameDataId;
  int max_counter_step = 2;
};

std::atomic<bool> interrupted{false};
extern "C" void on_interrupt(int) { interrupted.store(true); }

/// A JSON number, or null for NaN and infinities (JSON has neither).
std::string json_number(float value) {
  if (!std::isfinite(value)) return "null";
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", static_cast<double>(value));
  return text;
}

std::string to_json(const daemon::TickReport& report) {
  std::string json =
      "{\"tick\": " + std::to_string(report.tick) + ", \"stamp_ns\": " + std::to_string(report.stamp_ns) +
      ", \"state\": \"" + daemon::risk_state_name(report.state) +
      "\", \"early_warning\": " + (report.early_warning ? "true" : "false") +
      ", \"margin\": " + json_number(report.margin) + ", \"value\": " + json_number(report.value) +
      ", \"risk\": " + json_number(report.risk) + ", \"fault_flags\": " + std::to_string(report.faults) +
      ", \"rollout_steps\": " + std::to_string(report.rollout_steps) +
      ", \"rollout_cut_short\": " + (report.rollout_cut_short ? "true" : "false") + ", \"counterfactual_values\": [";
  for (std::uint8_t i = 0; i < report.counterfactual_count; ++i) {
    json += (i == 0 ? "" : ", ") + json_number(report.counterfactual_values[i]);
  }
  json += "], \"latency_us\": " + std::to_string(report.latency_us) +
          ", \"deadline_misses\": " + std::to_string(report.deadline_misses) + "}";
  return json;
}

/// V_t over the last reports as block characters, on a scale symmetric about
/// zero (the middle is V = 0) that grows with the largest |V| in the window.
std::string sparkline(const std::deque<float>& values) {
  static const char* const kBlocks[] = {"▁", "▂", "▃", "▄", "▅", "▆", "▇", "█"};
  float scale = 0.05F;
  for (float value : values) {
    if (std::isfinite(value)) scale = std::max(scale, std::fabs(value));
  }
  std::string line;
  for (float value : values) {
    if (!std::isfinite(value)) {
      line += "·";  // no assessment (FAULT)
      continue;
    }
    const float level = std::clamp((value / scale + 1.0F) / 2.0F, 0.0F, 1.0F);
    line += kBlocks[static_cast<int>(std::lround(level * 7.0F))];
  }
  return line;
}

daemon::DdsSettings settings_for(const MonitorOptions& options) {
  daemon::DdsSettings settings;
  settings.domain = options.domain;
  settings.cyclonedds_config = options.cyclonedds_config;
  settings.risk_topic = options.risk_topic;
  settings.health_topic = options.health_topic;
  // What lsred offers (daemon.cpp): a deadline of 1.5 periods, a lease of 3.
  const std::int64_t period_ns = static_cast<std::int64_t>(options.period_ms) * 1'000'000;
  settings.risk_deadline_ns = period_ns * 3 / 2;
  settings.risk_lease_ns = period_ns * 3;
  return settings;
}

int run_once(const MonitorOptions& options) {
  daemon::DdsSubscriber subscriber(settings_for(options));
  const auto report =
      subscriber.next_report(std::chrono::milliseconds(static_cast<std::int64_t>(options.timeout_s * 1e3)));
  if (!report) {
    std::fprintf(stderr, "lsre monitor: no report on %s (domain %u) within %.1f s\n", options.risk_topic.c_str(),
                 options.domain, options.timeout_s);
    return 1;
  }
  std::printf("%s\n", to_json(*report).c_str());
  return 0;
}

/// --request-recording: one request to lsred's recorder; 1 when no lsred listens.
int request_recording(const MonitorOptions& options) {
  daemon::DdsRecordRequester requester(settings_for(options), options.request_topic);
  const auto wait = std::chrono::milliseconds(static_cast<std::int64_t>(options.timeout_s * 1e3));
  if (!requester.request(options.request_recording, wait)) {
    std::fprintf(stderr, "lsre monitor: no lsred with recording on listens on %s (domain %u)\n",
                 options.request_topic.c_str(), options.domain);
    return 1;
  }
  std::printf("recording requested: %s\n", options.request_recording.c_str());
  return 0;
}

int run_view(const MonitorOptions& options) {
  daemon::DdsSubscriber subscriber(settings_for(options));
  std::signal(SIGINT, on_interrupt);
  const bool terminal = isatty(STDOUT_FILENO) != 0;
  std::deque<float> values;
  std::string health_line = "health: waiting";
  const auto end =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<std::int64_t>(options.seconds * 1e3));
  std::size_t reports = 0;
  while (!interrupted.load() && (options.seconds <= 0.0 || std::chrono::steady_clock::now() < end)) {
    if (const auto health = subscriber.next_health(std::chrono::milliseconds(0))) {
      char text[320];
      std::snprintf(text, sizeof(text),
                    "health: %llu ticks, compute median %.2f / p99 %.2f / max %.2f ms, model %s (%s), "
                    "recordings %llu written, %llu dropped",
                    static_cast<unsigned long long>(health->ticks), static_cast<double>(health->latency_median_ms),
                    static_cast<double>(health->latency_p99_ms), static_cast<double>(health->latency_max_ms),
                    health->model_id.c_str(), health->engine.c_str(),
                    static_cast<unsigned long long>(health->recordings_written),
                    static_cast<unsigned long long>(health->recordings_dropped));
      health_line = text;
    }
    const auto report = subscriber.next_report(std::chrono::milliseconds(200));
    if (!report) continue;
    ++reports;
    values.push_back(report->value);
    if (values.size() > 40) values.pop_front();
    char text[256];
    std::snprintf(text, sizeof(text),
                  "tick %6llu  %-7s %-7s  V %+.3f %s  g %+.3f  r %.2f  %.2f ms  misses %llu  faults 0x%05X",
                  static_cast<unsigned long long>(report->tick), daemon::risk_state_name(report->state),
                  report->early_warning ? "WARNING" : "", static_cast<double>(report->value), sparkline(values).c_str(),
                  static_cast<double>(report->margin), static_cast<double>(report->risk), report->latency_us / 1000.0,
                  static_cast<unsigned long long>(report->deadline_misses), report->faults);
    if (terminal) {
      std::printf("\x1b[2K\r%s\n\x1b[2K%s\x1b[1A\r", text, health_line.c_str());  // two lines, redrawn in place
    } else {
      std::printf("%s\n", text);
    }
    std::fflush(stdout);
  }
  if (terminal) std::printf("\n\n");
  return reports > 0 ? 0 : 1;
}

/// --can: the CAN risk frame through the receiver's checks; a timeout is three periods.
int run_can(const MonitorOptions& options) {
  CanMonitorOptions can;
  can.interface = options.can_interface;
  can.checks.can_id = options.can_id;
  can.checks.data_id = options.data_id;
  can.checks.max_counter_step = static_cast<std::uint8_t>(options.max_counter_step);
  can.checks.timeout_ns = static_cast<std::int64_t>(options.period_ms) * 3'000'000;
  can.once = options.once;
  can.wait_s = options.timeout_s;
  can.seconds = options.seconds;
  std::signal(SIGINT, on_interrupt);
  return watch_risk_frames(can, interrupted, stdout);
}

}  // namespace

void add_monitor_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<MonitorOptions>();
  CLI::App* command = app.add_subcommand("monitor", "Watch a running lsred over DDS");
  command->add_option("--domain", options->domain, "DDS domain id (lsred.toml [dds] domain)")->capture_default_str();
  command->add_option("--cyclonedds-config", options->cyclonedds_config,
                      "A CYCLONEDDS_URI value, for example file:///etc/lsre/cyclonedds.xml");
  command->add_option("--period-ms", options->period_ms, "lsred's tick.period_ms (the reader's QoS must match it)")
      ->check(CLI::Range(10, 10000))
      ->capture_default_str();
  command->add_option("--risk-topic", options->risk_topic)->capture_default_str();
  command->add_option("--health-topic", options->health_topic)->capture_default_str();
  command->add_flag("--once", options->once, "Print one report as JSON and exit (1 when none arrives)");
  command->add_option("--timeout", options->timeout_s, "With --once: seconds to wait for a report")
      ->capture_default_str();
  command->add_option("--seconds", options->seconds, "Watch this long (0: until Ctrl-C)")->capture_default_str();
  command->add_option("--request-recording", options->request_recording,
                      "Ask lsred's recorder to keep the seconds around now, with this reason, and exit "
                      "(waits --timeout for lsred)");
  command->add_option("--request-topic", options->request_topic, "lsred.toml [recorder] request_topic")
      ->capture_default_str();
  command->add_option("--can", options->can_interface,
                      "Watch lsred's risk frame on this CAN interface (can0, vcan0) instead of DDS, with the "
                      "E2E checks of CRC, counter sequence, value ranges and a timeout of three periods");
  command->add_option("--can-id", options->can_id, "With --can: lsred.toml [can_output] id")
      ->check(CLI::Range(0U, 0x1FFFFFFFU))
      ->capture_default_str();
  command->add_option("--data-id", options->data_id, "With --can: lsred.toml [can_output] data_id (the E2E data id)")
      ->capture_default_str();
  command
      ->add_option("--max-counter-step", options->max_counter_step,
                   "With --can: the largest alive-counter step taken as frames lost, not a broken sequence")
      ->check(CLI::Range(1, 14))
      ->capture_default_str();
  command->callback([options, &exit_code] {
    try {
      if (!options->can_interface.empty()) {
        exit_code = run_can(*options);
      } else if (!options->request_recording.empty()) {
        exit_code = request_recording(*options);
      } else {
        exit_code = options->once ? run_once(*options) : run_view(*options);
      }
    } catch (const std::exception& error) {
      std::fprintf(stderr, "lsre monitor: %s\n", error.what());
      exit_code = 1;
    }
  });
}

}  // namespace lsre::tools
