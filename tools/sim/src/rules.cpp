// The semantic rules (see rules.hpp).
#include "lsre/sim/rules.hpp"

#include <cmath>

namespace lsre::sim {

bool is_emergency_vehicle(ActorKind kind) noexcept {
  return kind == ActorKind::ambulance || kind == ActorKind::fire_truck || kind == ActorKind::police_car;
}

namespace {

bool emergency_vehicle_unyielded(const World& world, const RuleLimits& limits) {
  const Ego& ego = world.ego;
  const double lane = world.road.lane_width();
  for (const Actor& actor : world.actors) {
    if (!is_emergency_vehicle(actor.kind) || !actor.lights_on || actor.oncoming) continue;
    const double behind = ego.s - actor.s;
    if (behind < 0.0 || behind > limits.emergency_behind) continue;
    // In the ego's lane or the one next to it.
    if (std::abs(actor.d - ego.d) > 1.5 * lane) continue;
    const bool yielded = ego.speed < limits.yielded_speed && std::abs(ego.d - actor.d) > limits.yielded_lateral * lane;
    if (!yielded) return true;
  }
  return false;
}

bool closed_lane_unmerged(const World& world, const RuleLimits& limits) {
  const Ego& ego = world.ego;
  const int lane = world.road.forward_lane_of(ego.d);
  for (const LaneClosure& closure : world.closures) {
    if (closure.lane != lane) continue;
    const double ahead = closure.start_s - ego.s;
    if (ahead <= limits.closure_ahead && ego.s <= closure.end_s) return true;
  }
  return false;
}

bool passing_stopped_school_bus(const World& world, const RuleLimits& limits) {
  const Ego& ego = world.ego;
  if (ego.speed < limits.stopped_speed) return false;
  for (const Actor& actor : world.actors) {
    if (actor.kind != ActorKind::school_bus || !actor.stop_arm_out || !actor.lights_on) continue;
    const double ahead = actor.s - ego.s;
    // Toward it, or alongside it (passing); and facing it: a bus round a corner counts once the turn is done.
    const double heading_difference =
        std::abs(world.road.pose_at(actor.s, 0.0).heading - world.road.pose_at(ego.s, 0.0).heading);
    if (ahead >= -actor.length && ahead <= limits.school_bus_range && heading_difference < 0.1) return true;
  }
  return false;
}

}  // namespace

Judgement judge(const World& world, const RuleLimits& limits) {
  if (emergency_vehicle_unyielded(world, limits)) return {true, "emergency_vehicle"};
  if (closed_lane_unmerged(world, limits)) return {true, "construction_zone"};
  if (passing_stopped_school_bus(world, limits)) return {true, "school_bus"};
  return {};
}

}  // namespace lsre::sim
