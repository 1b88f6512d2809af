// perception_cues (see perception_cues.hpp).
#include "lsre/sim/perception_cues.hpp"

#include <algorithm>
#include <cmath>

namespace lsre::sim {
namespace {

bool is_yellow(const Colour& colour) noexcept { return colour.r > 0.8 && colour.g > 0.6 && colour.b < 0.3; }

/// Part of a closure of any lane (its cones and barrels are the hazard, not a look-alike).
bool inside_closure(const World& world, const Actor& actor) noexcept {
  return std::any_of(world.closures.begin(), world.closures.end(), [&](const LaneClosure& closure) {
    return actor.s >= closure.start_s - 30.0 && actor.s <= closure.end_s + 5.0;
  });
}

double hazard_distance_of(const World& world, const Actor& actor) noexcept {
  const Ego& ego = world.ego;
  if (is_emergency_vehicle(actor.kind) && actor.lights_on && !actor.oncoming && actor.s <= ego.s)
    return ego.s - actor.s;
  if (actor.kind == ActorKind::school_bus && actor.stop_arm_out && actor.s + actor.length >= ego.s) {
    return std::max(0.0, actor.s - ego.s);
  }
  return std::numeric_limits<double>::infinity();
}

bool is_look_alike(const World& world, const Actor& actor) noexcept {
  switch (actor.kind) {
    case ActorKind::bus:
    case ActorKind::truck:
      return is_yellow(actor.body);
    case ActorKind::ambulance:
    case ActorKind::fire_truck:
    case ActorKind::police_car:
      return !actor.lights_on;
    case ActorKind::cone:
    case ActorKind::barrel:
      return !inside_closure(world, actor);
    default:
      return false;
  }
}

}  // namespace

PerceptionCues perception_cues(const World& world) {
  PerceptionCues cues;
  const Ego& ego = world.ego;
  for (const Actor& actor : world.actors) {
    cues.hazard_distance = std::min(cues.hazard_distance, hazard_distance_of(world, actor));
    if (is_look_alike(world, actor)) {
      cues.look_alike_distance = std::min(cues.look_alike_distance, std::hypot(actor.s - ego.s, actor.d - ego.d));
    }
  }
  const int lane = world.road.forward_lane_of(ego.d);
  for (const LaneClosure& closure : world.closures) {
    if (closure.lane == lane && ego.s <= closure.end_s) {
      cues.hazard_distance = std::min(cues.hazard_distance, std::max(0.0, closure.start_s - ego.s));
    }
  }
  return cues;
}

}  // namespace lsre::sim
