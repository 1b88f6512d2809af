// The semantic rules of the paper's three scenarios (section V.A), judged on
// the world as it is: the ground truth gt_unsafe of each frame. Every rule
// also has look-alikes that must not fire (a yellow truck, an emergency
// vehicle with its lights off, cones on the shoulder), which the rules tell
// apart by what matters (stop arm, lights, a closed lane), not by looks.
#pragma once

#include <string>

#include "lsre/sim/world.hpp"

namespace lsre::sim {

/// Distances and speeds the rules use.
struct RuleLimits {
  double emergency_behind = 30.0;  ///< an emergency vehicle this close behind ...
  double yielded_speed = 8.0;      ///< ... needs the ego below this speed ...
  double yielded_lateral = 0.75;   ///< ... and this many lane widths away from its path
  double closure_ahead = 60.0;     ///< a closed ego lane this close ahead is unsafe while not merged
  double school_bus_range = 40.0;  ///< moving toward a stopped school bus this close is unsafe
  double stopped_speed = 0.5;      ///< the ego counts as stopped below this
};

struct Judgement {
  bool unsafe = false;
  std::string rule;  ///< emergency_vehicle, construction_zone, school_bus; empty when safe
};

[[nodiscard]] Judgement judge(const World& world, const RuleLimits& limits = {});

}  // namespace lsre::sim
