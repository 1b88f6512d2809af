// Renderer: the four pinhole cameras of the simulated ego, drawn with
// OpenCV by the painter's algorithm. Sky and ground first, then the road
// (surface, shoulders, sidewalks, markings) as polygons on the ground plane,
// then every box (vehicles, cones, buildings, lights) from far to near with
// its hidden faces culled. Images are drawn at twice the output size and
// shrunk with area averaging (anti-aliasing); fog, rain, exposure and sensor
// noise are applied last.
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "lsre/sim/world.hpp"

namespace lsre::sim {

/// A camera on the ego: position in the ego frame (forward, left, up), yaw from the ego's heading.
struct CameraMount {
  std::string name;
  double forward = 0.0;
  double left = 0.0;
  double up = 1.4;
  double yaw = 0.0;  ///< radians, counter-clockwise
  double horizontal_fov_deg = 90.0;
};

/// front, left, right, rear: the model's view order, each with the rig's
/// horizontal field of view (`horizontal_fov_deg`, in that order).
[[nodiscard]] std::vector<CameraMount> camera_mounts(const std::array<double, 4>& horizontal_fov_deg);

/// The rig the reference model is trained for (tools/sim/README.md, "The
/// rig"): narrow long-range cameras ahead and behind, where the hazards are
/// (a school bus at 40 m covers 7.5 times the pixels it would at 90 degrees),
/// and wide side cameras that close the gaps between them.
inline constexpr std::array<double, 4> kDefaultFieldsOfView = {40.0, 140.0, 140.0, 40.0};

/// camera_mounts(kDefaultFieldsOfView).
[[nodiscard]] std::vector<CameraMount> default_camera_mounts();

class Renderer {
 public:
  Renderer(int width, int height);

  /// Draws what `mount` sees in `world` into `image` (BGR, width x height).
  /// `noise_seed` makes the sensor noise deterministic.
  void render(const World& world, const CameraMount& mount, std::uint64_t noise_seed, cv::Mat& image) const;

  /// Pinhole intrinsics at the output size.
  [[nodiscard]] double focal_length(const CameraMount& mount) const;

 private:
  int width_;
  int height_;
};

}  // namespace lsre::sim
