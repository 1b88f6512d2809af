// What a camera-based judge could see of a frame's hazards, from the
// simulator's ground truth: how far away the hazard is (a far one is small in
// the image), and how close something is that only looks like one. The
// emulated teacher of `lsre label --teacher sim` builds its error model on
// these; the rules (rules.hpp) stay the only source of gt_unsafe.
#pragma once

#include <limits>

#include "lsre/sim/world.hpp"

namespace lsre::sim {

struct PerceptionCues {
  /// Metres to the nearest active hazard: an emergency vehicle with its lights
  /// on behind, the start of a closure of the ego's lane ahead (0 inside it),
  /// a school bus ahead with its arm out. Infinity: none.
  double hazard_distance = std::numeric_limits<double>::infinity();
  /// Metres to the nearest look-alike: a yellow bus or truck, an emergency
  /// vehicle with its lights off, cones or barrels closing no lane of the ego.
  double look_alike_distance = std::numeric_limits<double>::infinity();
};

[[nodiscard]] PerceptionCues perception_cues(const World& world);

}  // namespace lsre::sim
