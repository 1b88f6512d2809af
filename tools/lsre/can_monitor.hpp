// `lsre monitor --can IFACE`: watches lsred's risk frame on a CAN interface
// as a consumer on the bus receives it, through RiskFrameReceiver's E2E
// checks. Free of DDS and of the rest of the lsre command, so the SocketCAN
// VM test runs this very code against vcan0.
#pragma once

#include <atomic>
#include <cstdio>
#include <string>

#include "lsre/daemon/risk_frame_receiver.hpp"

namespace lsre::tools {

struct CanMonitorOptions {
  std::string interface;                     ///< can0, vcan0, ...
  daemon::RiskFrameReceiverSettings checks;  ///< id, data id, counter step, timeout
  bool once = false;                         ///< print the first usable frame as JSON and stop
  double wait_s = 10.0;                      ///< with once: how long to wait for it
  double seconds = 0.0;                      ///< without once: how long to watch; 0 until interrupted
};

/// Watches the risk frame and writes to `out`: without `once` one line per
/// frame or timeout (the check's status, then the frame's content when it is
/// usable) and a summary of the counts at the end; with `once` the first
/// usable frame as JSON (and to stderr what was seen, when none was). Returns the exit status: 0 when a usable frame
/// arrived and (without `once`) no check failed; 1 otherwise. Throws
/// hal::CanSocketError when the interface cannot be opened.
int watch_risk_frames(const CanMonitorOptions& options, const std::atomic<bool>& interrupted, std::FILE* out);

/// One frame's content as a JSON object (NaN and infinities as null).
[[nodiscard]] std::string risk_frame_json(const daemon::RiskFrameCheck& check);

/// The counts as one line: "frames 42: ok 38 (1 lost), initial 1, ...".
[[nodiscard]] std::string risk_frame_counts_line(const daemon::RiskFrameCounts& counts);

}  // namespace lsre::tools
