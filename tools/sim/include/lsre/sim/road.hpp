// Road: the simulated road as a centreline of pieces of constant curvature
// (straight, curved, a right-angle turn at an intersection), with lanes in
// both directions, shoulders and sidewalks. Everything on it is placed in road
// coordinates: s along the centreline, d across it (left positive). The ego's
// direction has its lanes at d < 0, lane 0 the rightmost; the oncoming lanes
// are at d > 0.
#pragma once

#include <vector>

namespace lsre::sim {

struct Point2 {
  double x = 0.0;
  double y = 0.0;
};

struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;  ///< radians, counter-clockwise from +x
};

struct RoadPiece {
  double length = 0.0;     ///< metres
  double curvature = 0.0;  ///< 1/m; positive turns left
};

class Road {
 public:
  /// Pieces from s = -start_offset on; the last piece (make it straight)
  /// extends to any s beyond, the first to any s before.
  Road(std::vector<RoadPiece> pieces, int lanes_forward, int lanes_backward, double lane_width = 3.5,
       double start_offset = 200.0);

  /// World pose of the road point (s, d), heading along the road.
  [[nodiscard]] Pose2 pose_at(double s, double d) const;
  [[nodiscard]] double curvature_at(double s) const;

  [[nodiscard]] int lanes_forward() const noexcept { return lanes_forward_; }
  [[nodiscard]] int lanes_backward() const noexcept { return lanes_backward_; }
  [[nodiscard]] double lane_width() const noexcept { return lane_width_; }
  /// Centre of forward lane `lane` (0 rightmost).
  [[nodiscard]] double forward_lane_centre(int lane) const noexcept;
  /// Centre of oncoming lane `lane` (0 nearest the centre line).
  [[nodiscard]] double backward_lane_centre(int lane) const noexcept;
  /// The forward lane d lies in, -1 right of them (shoulder), lanes_forward for oncoming.
  [[nodiscard]] int forward_lane_of(double d) const noexcept;
  [[nodiscard]] double right_edge() const noexcept { return -lanes_forward_ * lane_width_; }
  [[nodiscard]] double left_edge() const noexcept { return lanes_backward_ * lane_width_; }
  static constexpr double kShoulder = 2.5;
  static constexpr double kSidewalk = 3.0;

 private:
  struct Segment {
    double start_s;
    double length;
    double curvature;
    Pose2 start;  ///< centreline pose at start_s
  };
  const Segment& segment_at(double s) const;

  std::vector<Segment> segments_;
  int lanes_forward_;
  int lanes_backward_;
  double lane_width_;
};

}  // namespace lsre::sim
