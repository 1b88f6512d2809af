// write_recording: one recording as a clip folder in the project's format
// (docs/clip-format.md): meta.json, cam/<view>/NNNNNN.png, can.log in
// candump -l format, and the reports lsred published as reports.csv. A
// recording has no ground truth: its category is "unknown" and it has no
// events; meta.json's "recording" object says why and when it was kept.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "lsre/daemon/recorder.hpp"

namespace lsre::daemon {

struct RecordingTriggerEvent {
  std::uint64_t tick = 0;
  std::uint32_t triggers = 0;
  std::string reason;  ///< an external request's words; empty otherwise
};

/// A recording sealed by the recorder: everything write_recording needs,
/// copied out of the histories. Its buffers are reserved once and reused.
struct RecordingContents {
  std::string name;
  std::vector<RecorderTick> ticks;  ///< one clip frame per tick
  std::vector<hal::CanFrame> can_frames;
  std::vector<std::uint8_t> pixels;  ///< per tick, per view, width x height RGB
  std::vector<RecordingTriggerEvent> triggers;
};

/// Writes `contents` into `folder` (created; it must not exist). Throws
/// std::runtime_error naming the file on any I/O error (a full disk).
void write_recording(const RecordingContents& contents, const RecorderSettings& settings,
                     const std::filesystem::path& folder);

}  // namespace lsre::daemon
