// `lsre monitor --can` (see can_monitor.hpp).
#include "can_monitor.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "lsre/daemon/tick_report.hpp"
#include "lsre/hal/socketcan.hpp"
#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::tools {
namespace {

constexpr std::int64_t kReceiveWaitNs = 20'000'000;  // how often timeouts and the end are looked at

/// `value` with `format`, or `absent` for NaN (the frame's "not available").
std::string number_or(const char* format, float value, const char* absent) {
  if (!std::isfinite(value)) return absent;
  char text[32];
  std::snprintf(text, sizeof(text), format, static_cast<double>(value));
  return text;
}

std::string frame_line(const daemon::RiskFrameCheck& check) {
  char text[200];
  const daemon::DecodedRiskFrame& frame = check.frame;
  if (check.status == daemon::RiskFrameStatus::malformed) {
    std::snprintf(text, sizeof(text), "malformed: %s", check.problem);
    return text;
  }
  if (!check.usable()) {
    std::snprintf(text, sizeof(text), "counter %2u  %s", frame.counter, daemon::risk_frame_status_name(check.status));
    return text;
  }
  char status[32];
  if (check.status == daemon::RiskFrameStatus::ok_some_lost) {
    std::snprintf(status, sizeof(status), "%u lost", check.lost);
  } else {
    std::snprintf(status, sizeof(status), "ok");
  }
  std::snprintf(text, sizeof(text), "counter %2u  %-7s  %-7s %-7s  g %s  V %s  r %s  faults 0x%02X%s%s", frame.counter,
                status, daemon::risk_state_name(frame.state), frame.warning ? "WARNING" : "",
                number_or("%+.3f", frame.margin, "n/a").c_str(), number_or("%+.3f", frame.value, "n/a").c_str(),
                number_or("%.3f", frame.risk, "n/a").c_str(), frame.fault_summary,
                frame.rollout_cut_short ? "  rollout cut short" : "", frame.deadline_missed ? "  deadline missed" : "");
  return text;
}

std::int64_t seconds_to_ns(double seconds) { return static_cast<std::int64_t>(seconds * 1e9); }

}  // namespace

std::string risk_frame_json(const daemon::RiskFrameCheck& check) {
  const daemon::DecodedRiskFrame& frame = check.frame;
  return std::string("{\"counter\": ") + std::to_string(frame.counter) + ", \"check\": \"" +
         daemon::risk_frame_status_name(check.status) + "\", \"state\": \"" + daemon::risk_state_name(frame.state) +
         "\", \"early_warning\": " + (frame.warning ? "true" : "false") +
         ", \"margin\": " + number_or("%.6g", frame.margin, "null") +
         ", \"value\": " + number_or("%.6g", frame.value, "null") +
         ", \"risk\": " + number_or("%.6g", frame.risk, "null") +
         ", \"fault_summary\": " + std::to_string(frame.fault_summary) +
         ", \"rollout_cut_short\": " + (frame.rollout_cut_short ? "true" : "false") +
         ", \"deadline_missed\": " + (frame.deadline_missed ? "true" : "false") + "}";
}

std::string risk_frame_counts_line(const daemon::RiskFrameCounts& counts) {
  char text[256];
  std::snprintf(text, sizeof(text),
                "frames %llu: ok %llu (%llu lost), initial %llu, repeated %llu, wrong sequence %llu, wrong CRC %llu, "
                "malformed %llu; timeouts %llu",
                static_cast<unsigned long long>(counts.frames()), static_cast<unsigned long long>(counts.ok),
                static_cast<unsigned long long>(counts.lost), static_cast<unsigned long long>(counts.initial),
                static_cast<unsigned long long>(counts.repeated),
                static_cast<unsigned long long>(counts.wrong_sequence),
                static_cast<unsigned long long>(counts.wrong_crc), static_cast<unsigned long long>(counts.malformed),
                static_cast<unsigned long long>(counts.timeouts));
  return text;
}

int watch_risk_frames(const CanMonitorOptions& options, const std::atomic<bool>& interrupted, std::FILE* out) {
  const std::uint32_t id = options.checks.can_id;
  hal::SocketCan socket({options.interface, {{id, id > 0x7FF}}, false, true});
  const std::int64_t start_ns = rt::monotonic_now_ns();
  daemon::RiskFrameReceiver receiver(options.checks, start_ns);
  const double limit_s = options.once ? options.wait_s : options.seconds;
  const std::int64_t end_ns = limit_s > 0.0 ? start_ns + seconds_to_ns(limit_s) : INT64_MAX;
  bool reported_down = false;
  while (!interrupted.load() && rt::monotonic_now_ns() < end_ns) {
    hal::CanFrame frame;
    const hal::CanReceiveStatus received = socket.receive(frame, kReceiveWaitNs);
    const std::int64_t now_ns = rt::monotonic_now_ns();
    if (received == hal::CanReceiveStatus::frame) {
      reported_down = false;
      const daemon::RiskFrameCheck check = receiver.receive(frame, now_ns);
      if (options.once) {
        if (!check.usable()) continue;
        std::fprintf(out, "%s\n", risk_frame_json(check).c_str());
        return 0;
      }
      std::fprintf(out, "%s\n", frame_line(check).c_str());
    } else if (received == hal::CanReceiveStatus::interface_down && !reported_down) {
      std::fprintf(out, "%s is down; waiting for it to come up (ip link set %s up)\n", options.interface.c_str(),
                   options.interface.c_str());
      reported_down = true;
    } else if (received == hal::CanReceiveStatus::failed) {
      std::fprintf(out, "receiving on %s failed: %s\n", options.interface.c_str(),
                   std::strerror(socket.error_number()));
      return 1;
    }
    if (receiver.check_timeout(now_ns) == daemon::RiskFrameStatus::timeout && !options.once) {
      std::fprintf(out, "timeout: no usable frame for %lld ms\n",
                   static_cast<long long>(options.checks.timeout_ns / 1'000'000));
    }
    std::fflush(out);
  }
  if (options.once) {
    std::fprintf(stderr,
                 "lsre monitor: no usable risk frame 0x%X on %s within %.1f s (%s); is lsred running with "
                 "[can_output] on this interface, and are --can-id and --data-id its id and data_id?\n",
                 id, options.interface.c_str(), options.wait_s, risk_frame_counts_line(receiver.counts()).c_str());
    return 1;
  }
  const daemon::RiskFrameCounts& counts = receiver.counts();
  std::fprintf(out, "%s\n", risk_frame_counts_line(counts).c_str());
  return counts.ok > 0 && counts.failures() == 0 ? 0 : 1;
}

}  // namespace lsre::tools
