// A clip on disk (docs/architecture.md section 6): its meta.json, where its images are,
// and its ego state and actions per frame, decoded from can.log through the
// same DBC decoder the vehicle uses. Shared by `lsre label`, `lsre train` and
// `lsre eval`; every problem is reported with the file (and line or key).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lsre::dataset {

struct ClipEvent {
  double onset_s = 0.0;
  double end_s = 0.0;
  std::string rule;
};

struct ClipMeta {
  std::string folder;
  std::string source;    ///< "lsre sim" for simulated clips
  std::string category;  ///< emergency_vehicle, construction_zone, school_bus, normal
  std::string variant;   ///< indist, fewshot
  std::uint64_t seed = 0;
  std::string ego_driving = "scripted";  ///< simulated clips: scripted, or varied (the world model's drives)
  double fps = 10.0;
  int frames = 0;
  double duration_s = 0.0;
  std::int64_t can_log_start_ns = 0;
  std::vector<std::string> views;  ///< camera names in meta.json's order
  /// Each camera's horizontal field of view in degrees, in the order of
  /// `views`; 0 where meta.json does not give it.
  std::vector<double> horizontal_fov_deg;
  std::vector<ClipEvent> events;
};

/// Reads `folder`/meta.json; throws std::runtime_error naming the file and key.
ClipMeta load_clip_meta(const std::string& folder);

/// `folder`/cam/<view>/<frame:06d>.png, or .jpg where that exists.
std::string view_image_path(const std::string& folder, const std::string& view, int frame);

/// Ego state s_t (speed, longitudinal acceleration, yaw rate, steering angle)
/// and action a_t (acceleration command, steering command) at one frame.
struct EgoSample {
  std::array<float, 4> ego{};
  std::array<float, 2> action{};
  /// -1: every quantity valid; else the first quantity (hal::EgoQuantity)
  /// stale or out of range at this frame (read_clip_ego_as_logged only).
  int invalid_quantity = -1;
  [[nodiscard]] bool valid() const noexcept { return invalid_quantity < 0; }
};

/// lsred.toml's default [can] timeout_ms: a quantity older than this is stale.
inline constexpr std::int64_t kEgoTimeoutNs = 200'000'000;

/// One sample per frame: the latest value of each quantity logged at or before
/// the frame's time (can_log_start_ns + frame / fps), as lockstep replay hands
/// them to the daemon. Throws naming the clip and frame when a quantity has
/// not been logged in the kEgoTimeoutNs before it (the daemon would report
/// FAULT there), or the log has lines that are not frames.
std::vector<EgoSample> read_clip_ego(const ClipMeta& meta, const std::string& dbc_path);

/// As read_clip_ego, but a frame without a valid quantity is marked (its
/// invalid_quantity), not refused: lsred's recordings of a CAN fault hold
/// such frames, as the daemon saw them. Lines that are not frames still throw.
std::vector<EgoSample> read_clip_ego_as_logged(const ClipMeta& meta, const std::string& dbc_path);

}  // namespace lsre::dataset
