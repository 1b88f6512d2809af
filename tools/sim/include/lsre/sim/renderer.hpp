// Renderer: the four pinhole cameras of the simulated ego, drawn with
// OpenCV by the painter's algorithm. Sky and ground first, then the road
// (surface, shoulders, sidewalks, markings) as polygons on the ground plane,
// then every box (vehicles, cones, buildings, lights) from far to near with
// its hidden faces culled. Images are drawn at twice the output size and
// shrunk with area averaging (anti-aliasing); fog, rain, exposure and sensor
// noise are applied last.
#pragma once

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

/// front, left, right, rear: the model's view order.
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
