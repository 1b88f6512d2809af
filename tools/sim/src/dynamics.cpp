// Dynamics (see dynamics.hpp).
#include "lsre/sim/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lsre/sim/rules.hpp"

namespace lsre::sim {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kMaxAcceleration = 1.8;
constexpr double kComfortableBraking = 3.0;
constexpr double kHardestBraking = 7.0;

bool is_vehicle(ActorKind kind) {
  return kind != ActorKind::cone && kind != ActorKind::barrel && kind != ActorKind::arrow_board &&
         kind != ActorKind::building;
}

struct Leader {
  double gap = kInfinity;
  double speed = 0.0;
};

/// The nearest vehicle ahead of `s` in the same lane (within half a lane of `d`), ego included when asked.
Leader leader_of(const World& world, double s, double d, double own_length, const Actor* self, bool include_ego) {
  Leader leader;
  const double half_lane = 0.5 * world.road.lane_width();
  auto consider = [&](double other_s, double other_d, double other_length, double other_speed) {
    if (std::abs(other_d - d) > half_lane) return;
    const double gap = other_s - s - 0.5 * (own_length + other_length);
    if (other_s > s && gap < leader.gap) leader = {std::max(gap, 0.1), other_speed};
  };
  for (const Actor& actor : world.actors) {
    if (&actor == self || !is_vehicle(actor.kind) || actor.oncoming) continue;
    consider(actor.s, actor.d, actor.length, actor.speed);
  }
  if (include_ego) consider(world.ego.s, world.ego.d, Ego::kLength, world.ego.speed);
  return leader;
}

void apply_ego_script(World& world) {
  Ego& ego = world.ego;
  const bool due = world.time >= ego.comply_time || ego.s >= ego.comply_s;
  if (!due || ego.comply_action == ComplyAction::none) return;
  const Road& road = world.road;
  switch (ego.comply_action) {
    case ComplyAction::none:
      break;
    case ComplyAction::yield_right_and_slow: {
      // To the rightmost lane; from there onto the shoulder.
      const double rightmost = road.forward_lane_centre(0);
      ego.target_d = road.forward_lane_of(ego.d) == 0 ? rightmost - 0.8 * road.lane_width() : rightmost;
      ego.desired_speed = 4.0;
      break;
    }
    case ComplyAction::merge:
      ego.target_d = road.forward_lane_centre(ego.merge_lane);
      break;
    case ComplyAction::stop:
      ego.desired_speed = 0.0;
      break;
  }
  ego.comply_action = ComplyAction::none;  // done once; the new targets stay
}

/// The speed the road allows ahead: lateral acceleration at most 2.5 m/s^2 in the curves of the next 40 m.
double curve_speed_limit(const Road& road, double s) {
  double limit = std::numeric_limits<double>::infinity();
  for (double ahead = 0.0; ahead <= 40.0; ahead += 4.0) {
    const double curvature = std::abs(road.curvature_at(s + ahead));
    if (curvature > 1e-6) limit = std::min(limit, std::sqrt(2.5 / curvature) + 0.1 * ahead);
  }
  return limit;
}

void step_ego(World& world, double dt) {
  Ego& ego = world.ego;
  apply_ego_script(world);
  const Leader leader = leader_of(world, ego.s, ego.d, Ego::kLength, nullptr, false);
  const double desired = std::min(ego.desired_speed, curve_speed_limit(world.road, ego.s));
  double command = idm_acceleration(ego.speed, desired, leader.gap, ego.speed - leader.speed);
  command = std::clamp(command, -kHardestBraking, kMaxAcceleration);
  const double curvature = world.road.curvature_at(ego.s);
  const double lookahead = std::max(8.0, 1.2 * ego.speed);
  const double wanted_heading = std::atan2(ego.target_d - ego.d, lookahead);
  const double steering_command =
      std::clamp(std::atan(Ego::kWheelbase * curvature) + 1.5 * (wanted_heading - ego.heading_offset), -0.5, 0.5);
  // The vehicle follows its commands with a short lag.
  ego.acceleration += (command - ego.acceleration) * std::min(1.0, dt / 0.25);
  ego.steering += (steering_command - ego.steering) * std::min(1.0, dt / 0.15);
  ego.acceleration_command = command;
  ego.steering_command = steering_command;
  const double speed = std::max(0.0, ego.speed + ego.acceleration * dt);
  if (speed == 0.0 && ego.acceleration < 0.0) ego.acceleration = 0.0;
  ego.yaw_rate = speed / Ego::kWheelbase * std::tan(ego.steering);
  const double ds = speed * std::cos(ego.heading_offset) / (1.0 - curvature * ego.d);
  ego.s += ds * dt;
  ego.d += speed * std::sin(ego.heading_offset) * dt;
  ego.heading_offset += (ego.yaw_rate - curvature * ds) * dt;
  ego.speed = speed;
}

void apply_actor_script(World& world, Actor& actor) {
  const double t = world.time;
  if (t >= actor.lights_on_from && t < actor.lights_off_from && actor.kind != ActorKind::school_bus) {
    actor.lights_on = true;
  }
  if (t >= actor.lights_off_from && actor.kind != ActorKind::school_bus) actor.lights_on = false;
  if (actor.kind == ActorKind::school_bus) {
    const bool stopping = t >= actor.stop_from && t < actor.depart_from;
    if (stopping) actor.desired_speed = 0.0;
    // Arm out and lights on once it has stopped, until it departs.
    actor.stop_arm_out = actor.lights_on = stopping && std::abs(actor.speed) < 0.1;
    if (t >= actor.depart_from) actor.desired_speed = 9.0;
  }
}

void step_actor(World& world, Actor& actor, double dt) {
  apply_actor_script(world, actor);
  if (!actor.drives) {
    actor.s += actor.speed * dt;
    return;
  }
  const double direction = actor.oncoming ? -1.0 : 1.0;
  double acceleration = 0.0;
  if (actor.oncoming) {
    acceleration = idm_acceleration(std::abs(actor.speed), actor.desired_speed, kInfinity, 0.0);
  } else {
    const Leader leader = leader_of(world, actor.s, actor.d, actor.length, &actor, true);
    // An emergency vehicle on a call closes right up before it passes: it
    // only brakes for the vehicle ahead when it is about to hit it.
    const bool on_call = is_emergency_vehicle(actor.kind) && actor.lights_on;
    const double considered_gap = on_call && leader.gap > 12.0 ? kInfinity : leader.gap;
    acceleration = idm_acceleration(actor.speed, actor.desired_speed, considered_gap, actor.speed - leader.speed);
    // An emergency vehicle with its lights on does not wait behind a slower vehicle: it pulls out to pass.
    if (on_call && leader.gap < 12.0 && leader.speed < actor.speed) {
      const double lane = world.road.lane_width();
      const double left = actor.target_d + lane;
      actor.target_d = left < world.road.left_edge() ? left : actor.target_d;
      acceleration = std::max(acceleration, -1.0);  // it overtakes rather than brakes hard
    }
  }
  acceleration = std::clamp(acceleration, -kHardestBraking, kMaxAcceleration);
  const double speed = std::max(0.0, std::abs(actor.speed) + acceleration * dt);
  actor.speed = direction * speed;
  actor.s += actor.speed * dt;
  // Lane changes at about 1 m/s sideways.
  const double lateral = std::clamp(actor.target_d - actor.d, -1.0 * dt, 1.0 * dt);
  actor.d += lateral;
}

}  // namespace

double idm_acceleration(double speed, double desired, double gap, double closing_speed) noexcept {
  constexpr double kMinimumGap = 2.5;
  constexpr double kTimeHeadway = 1.4;
  const double free_road =
      desired <= 0.1 ? -kComfortableBraking * std::min(1.0, speed / 2.0) : 1.0 - std::pow(speed / desired, 4.0);
  double interaction = 0.0;
  if (std::isfinite(gap)) {
    const double wanted_gap =
        kMinimumGap +
        std::max(0.0, speed * kTimeHeadway +
                          speed * closing_speed / (2.0 * std::sqrt(kMaxAcceleration * kComfortableBraking)));
    interaction = (wanted_gap / gap) * (wanted_gap / gap);
  }
  if (desired <= 0.1) return free_road - kMaxAcceleration * interaction;
  return kMaxAcceleration * (free_road - interaction);
}

void step(World& world, double dt) {
  step_ego(world, dt);
  for (Actor& actor : world.actors) step_actor(world, actor, dt);
  world.time += dt;
  // The camera's exposure drifts a little, as auto-exposure does.
  world.lighting.exposure += 0.02 * std::sin(world.time * 0.7) * dt;
}

}  // namespace lsre::sim
