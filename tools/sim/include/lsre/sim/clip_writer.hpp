// Simulating one clip and writing it in the format of docs/architecture.md section 6:
// meta.json (source, category, variant, seed, fps, cameras with their
// intrinsics and mounting, lighting, road, events), cam/<view>/NNNNNN.png,
// can.log (candump -l, encoded with config/ego.dbc at 50 Hz) and labels.csv
// (gt_unsafe per frame; teacher columns empty). The clip is written under a
// temporary name and renamed when complete, so a half-written clip never
// looks like one.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "lsre/hal/dbc.hpp"
#include "lsre/sim/perception_cues.hpp"
#include "lsre/sim/renderer.hpp"
#include "lsre/sim/scenario.hpp"

namespace lsre::sim {

struct ClipOptions {
  int width = 64;  ///< of each view, in pixels (the model uses 64 x 64; a VLM wants more, say 384 x 216)
  int height = 64;
  double fps = 10.0;
  std::string dbc_path;  ///< config/ego.dbc
  /// Horizontal field of view of front, left, right and rear, in degrees.
  std::array<double, 4> horizontal_fov_deg = kDefaultFieldsOfView;
};

struct HazardEvent {
  double onset_s = 0.0;
  double end_s = 0.0;
  std::string rule;
};

struct ClipSummary {
  std::string folder;
  int frames = 0;
  int unsafe_frames = 0;
  std::vector<HazardEvent> events;
};

/// Simulates `spec` and writes it to `folder`, replacing a clip there. Throws
/// std::runtime_error naming the file on I/O errors; nothing half-written is left.
ClipSummary write_clip(const ClipSpec& spec, const ClipOptions& options, const std::string& folder);

/// The per-frame labels and events of `spec` without rendering (fast; tests,
/// statistics and the emulated teacher, which re-simulates a clip from its meta.json).
struct ClipLabels {
  std::vector<bool> unsafe;
  std::vector<std::string> rules;
  std::vector<PerceptionCues> cues;
  std::vector<HazardEvent> events;
};
[[nodiscard]] ClipLabels simulate_labels(const ClipSpec& spec, double fps = 10.0);

}  // namespace lsre::sim
