// Road (see road.hpp).
#include "lsre/sim/road.hpp"

#include <cmath>
#include <stdexcept>

namespace lsre::sim {
namespace {

/// Moves `start` along an arc of `length` with `curvature` (a straight line at 0).
Pose2 advance(const Pose2& start, double length, double curvature) {
  if (std::abs(curvature) < 1e-9) {
    return {start.x + length * std::cos(start.heading), start.y + length * std::sin(start.heading), start.heading};
  }
  const double heading = start.heading + curvature * length;
  return {start.x + (std::sin(heading) - std::sin(start.heading)) / curvature,
          start.y - (std::cos(heading) - std::cos(start.heading)) / curvature, heading};
}

}  // namespace

Road::Road(std::vector<RoadPiece> pieces, int lanes_forward, int lanes_backward, double lane_width, double start_offset)
    : lanes_forward_(lanes_forward), lanes_backward_(lanes_backward), lane_width_(lane_width) {
  if (pieces.empty() || lanes_forward < 1 || lanes_backward < 0 || lane_width <= 0.0) {
    throw std::invalid_argument("road: needs a piece, a forward lane and a positive lane width");
  }
  // The road is laid out so that s = 0 is at the world origin heading +x.
  Pose2 pose{-start_offset, 0.0, 0.0};
  double s = -start_offset;
  for (const RoadPiece& piece : pieces) {
    segments_.push_back({s, piece.length, piece.curvature, pose});
    pose = advance(pose, piece.length, piece.curvature);
    s += piece.length;
  }
}

const Road::Segment& Road::segment_at(double s) const {
  for (std::size_t i = segments_.size(); i-- > 0;) {
    if (s >= segments_[i].start_s) return segments_[i];
  }
  return segments_.front();  // before the start: the first piece, extended backwards
}

double Road::curvature_at(double s) const { return segment_at(s).curvature; }

Pose2 Road::pose_at(double s, double d) const {
  const Segment& segment = segment_at(s);
  const Pose2 centre = advance(segment.start, s - segment.start_s, segment.curvature);
  return {centre.x - d * std::sin(centre.heading), centre.y + d * std::cos(centre.heading), centre.heading};
}

double Road::forward_lane_centre(int lane) const noexcept { return -(lanes_forward_ - lane - 0.5) * lane_width_; }
double Road::backward_lane_centre(int lane) const noexcept { return (lane + 0.5) * lane_width_; }

int Road::forward_lane_of(double d) const noexcept {
  if (d >= 0.0) return lanes_forward_;
  if (d < right_edge()) return -1;
  return lanes_forward_ - 1 - static_cast<int>(std::floor(-d / lane_width_));
}

}  // namespace lsre::sim
