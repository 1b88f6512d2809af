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
constexpr double kMaxSteering = 0.5;  // road-wheel angle, radians

bool is_vehicle(ActorKind kind) {
  return kind != ActorKind::cone && kind != ActorKind::barrel && kind != ActorKind::arrow_board &&
         kind != ActorKind::building;
}

struct Leader {
  double gap = kInfinity;
  double speed = 0.0;
};

/// The nearest obstacle ahead of a body `own_width` wide at `d`: anything
/// it would touch going straight on (vehicles going the same way, the ego
/// when asked, cones, barrels and boards), or, for traffic in the ego's
/// direction, the start of a lane closure, which stands still. `forward` is
/// the direction of travel along s.
Leader leader_of(const World& world, double s, double d, double own_length, double own_width, const Actor* self,
                 bool include_ego, bool forward) {
  Leader leader;
  const double sign = forward ? 1.0 : -1.0;
  auto consider = [&](double other_s, double other_d, double other_length, double other_width, double other_speed) {
    if (std::abs(other_d - d) > 0.5 * (own_width + other_width) + 0.3) return;
    const double ahead = sign * (other_s - s);
    const double gap = ahead - 0.5 * (own_length + other_length);
    if (ahead > 0.0 && gap < leader.gap) leader = {std::max(gap, 0.1), other_speed};
  };
  for (const Actor& actor : world.actors) {
    if (&actor == self || actor.kind == ActorKind::building) continue;
    if (is_vehicle(actor.kind) && actor.oncoming == forward) continue;  // oncoming traffic is not ahead of us
    consider(actor.s, actor.d, actor.length, actor.width, std::abs(actor.speed));
  }
  if (include_ego && forward) consider(world.ego.s, world.ego.d, Ego::kLength, Ego::kWidth, world.ego.speed);
  if (forward) {
    for (const LaneClosure& closure : world.closures) {
      const double centre = world.road.forward_lane_centre(closure.lane);
      if (s < closure.end_s) {
        consider(std::max(closure.start_s - 2.5, s + 0.5 * own_length + 0.2), centre, 0.0,
                 world.road.lane_width() - 0.6, 0.0);
      }
    }
  }
  return leader;
}

/// Whether the oncoming lane at `d` is clear of oncoming traffic for `distance` metres ahead of `s`.
bool oncoming_lane_clear(const World& world, double s, double d, double distance) {
  for (const Actor& actor : world.actors) {
    if (!actor.oncoming || std::abs(actor.d - d) > 0.5 * world.road.lane_width()) continue;
    if (actor.s > s - 10.0 && actor.s < s + distance) return false;
  }
  return true;
}

/// Whether a vehicle of `length` could be at (s, d) without touching another (a gap of `margin` m).
bool lane_is_free(const World& world, double s, double d, double length, const Actor* self, double margin) {
  const double half_lane = 0.5 * world.road.lane_width();
  auto clear = [&](double other_s, double other_d, double other_length) {
    return std::abs(other_d - d) > half_lane || std::abs(other_s - s) > 0.5 * (length + other_length) + margin;
  };
  for (const Actor& actor : world.actors) {
    if (&actor != self && !clear(actor.s, actor.d, actor.length)) return false;
  }
  return self == nullptr || clear(world.ego.s, world.ego.d, Ego::kLength);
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
      // One lane to the right; from the rightmost lane onto the shoulder.
      const int lane = road.forward_lane_of(ego.d);
      ego.target_d =
          lane <= 0 ? road.forward_lane_centre(0) - 0.8 * road.lane_width() : road.forward_lane_centre(lane - 1);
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

/// What the ego's driver asks for: car following toward its desired speed,
/// lane keeping toward target_d, after the script has set both.
EgoCommands driver_commands(World& world) {
  Ego& ego = world.ego;
  apply_ego_script(world);
  const Leader leader = leader_of(world, ego.s, ego.d, Ego::kLength, Ego::kWidth, nullptr, false, true);
  const double desired = std::min(ego.desired_speed, curve_speed_limit(world.road, ego.s));
  const double command = idm_acceleration(ego.speed, desired, leader.gap, ego.speed - leader.speed);
  const double curvature = world.road.curvature_at(ego.s);
  const double lookahead = std::max(8.0, 1.2 * ego.speed);
  const double wanted_heading = std::atan2(ego.target_d - ego.d, lookahead);
  // Steering limited so that the lateral acceleration stays below 3 m/s^2 (a comfortable lane change).
  const double max_steering =
      std::min(kMaxSteering, std::atan(3.0 * Ego::kWheelbase / std::max(1.0, ego.speed * ego.speed)) +
                                 std::abs(std::atan(Ego::kWheelbase * curvature)));
  const double steering_command =
      std::clamp(std::atan(Ego::kWheelbase * curvature) + 1.5 * (wanted_heading - ego.heading_offset), -max_steering,
                 max_steering);
  return {std::clamp(command, -kHardestBraking, kMaxAcceleration), steering_command};
}

/// Whether another vehicle is too close for the ego to go on with a stretch
/// of constant commands: one ahead within a second, one behind closing within
/// two seconds (it could not stop for a hard brake), or, while it steers, one
/// beside it on the side it drifts to.
bool too_close_for_an_episode(const World& world) {
  const Ego& ego = world.ego;
  const Leader leader = leader_of(world, ego.s, ego.d, Ego::kLength, Ego::kWidth, nullptr, false, true);
  if (leader.gap < std::max(6.0, ego.speed)) return true;
  const bool steering = ego.plan && ego.plan->steering != 0.0;
  for (const Actor& actor : world.actors) {
    if (actor.kind == ActorKind::building) continue;
    const double lateral = actor.d - ego.d;
    const bool on_drift_side = ego.plan && ego.plan->steering * lateral > 0.0;
    if (!is_vehicle(actor.kind)) {  // a cone or a board on the side it drifts to
      if (steering && on_drift_side && std::abs(lateral) < 3.0 && actor.s > ego.s && actor.s - ego.s < 30.0) {
        return true;
      }
      continue;
    }
    // A vehicle passing it: the ego holds its speed and lane until it is by.
    if (actor.overtaking && std::abs(actor.s - ego.s) < 40.0) return true;
    const double reach = 0.5 * (actor.width + Ego::kWidth);
    const double gap = ego.s - actor.s - 0.5 * (actor.length + Ego::kLength);
    if (!actor.oncoming && std::abs(lateral) < reach + 0.3 && gap > -0.5 * (actor.length + Ego::kLength) &&
        gap < 6.0 + 2.0 * std::max(0.0, actor.speed - ego.speed)) {
      return true;
    }
    if (steering && on_drift_side && std::abs(lateral) < reach + world.road.lane_width() &&
        std::abs(actor.s - ego.s) < 12.0 + 0.5 * actor.length) {
      return true;
    }
    // Nor steer off with traffic coming up behind, which may be about to take the lane back.
    if (steering && !actor.oncoming && gap > 0.0 && gap < 40.0 && std::abs(lateral) < 2.0 * world.road.lane_width()) {
      return true;
    }
  }
  return false;
}

/// Starts the next episode once its time has come, and ends the one under way
/// at its end, or early when another vehicle comes too close (the driver
/// takes over rather than drive into it).
void follow_episodes(World& world) {
  Ego& ego = world.ego;
  const double t = world.time;
  if (ego.plan_from_episode) {
    if (t >= ego.episode_end || too_close_for_an_episode(world)) {
      ego.plan.reset();
      ego.plan_from_episode = false;
    }
    return;
  }
  if (ego.episodes.empty() || t < ego.episodes.front().start_time) return;
  const EgoEpisode episode = ego.episodes.front();
  ego.episodes.erase(ego.episodes.begin());
  // Only from a settled drive: a command held mid lane change would steer on across the road.
  const double settled_steering = std::atan(Ego::kWheelbase * world.road.curvature_at(ego.s));
  if (t >= episode.end_time || std::abs(ego.steering_command - settled_steering) > 0.01) return;
  ego.plan = EgoCommands{std::isnan(episode.acceleration) ? ego.acceleration_command : episode.acceleration,
                         std::isnan(episode.steering) ? ego.steering_command : episode.steering};
  ego.plan_from_episode = true;
  ego.episode_end = episode.end_time;
  if (too_close_for_an_episode(world)) {  // not now: skipped, not postponed
    ego.plan.reset();
    ego.plan_from_episode = false;
  }
}

void step_ego(World& world, double dt) {
  Ego& ego = world.ego;
  follow_episodes(world);
  // A plan is held to what the car can do, not to what its driver would find comfortable.
  const EgoCommands commands = ego.plan
                                   ? EgoCommands{std::clamp(ego.plan->acceleration, -kHardestBraking, kMaxAcceleration),
                                                 std::clamp(ego.plan->steering, -kMaxSteering, kMaxSteering)}
                                   : driver_commands(world);
  const double curvature = world.road.curvature_at(ego.s);
  // The vehicle follows its commands with a short lag.
  ego.acceleration += (commands.acceleration - ego.acceleration) * std::min(1.0, dt / 0.25);
  ego.steering += (commands.steering - ego.steering) * std::min(1.0, dt / 0.15);
  ego.acceleration_command = commands.acceleration;
  ego.steering_command = commands.steering;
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

/// An emergency vehicle on a call: closes up on the vehicle ahead and passes
/// it in the lane to the left once that lane is free; back in its lane after.
double emergency_acceleration(World& world, Actor& actor, const Leader& leader) {
  const double lane = world.road.lane_width();
  if (!actor.overtaking && leader.gap < 15.0 && leader.speed < std::abs(actor.speed)) {
    const double left = actor.d + lane;
    // Into an oncoming lane only with 8 s of it clear at both speeds.
    const bool clear = left < 0.0 || oncoming_lane_clear(world, actor.s, left, 8.0 * (std::abs(actor.speed) + 15.0));
    if (left < world.road.left_edge() && clear && lane_is_free(world, actor.s, left, actor.length, &actor, 4.0)) {
      actor.overtaking = true;
      actor.home_d = actor.d;
      actor.target_d = left;
    }
  }
  if (actor.overtaking && std::abs(actor.d - actor.target_d) < 0.05 && actor.target_d != actor.home_d &&
      lane_is_free(world, actor.s - 4.0, actor.home_d, actor.length + 8.0, &actor, 2.0)) {
    actor.target_d = actor.home_d;  // passed: back in its lane
  }
  if (actor.overtaking && std::abs(actor.d - actor.home_d) < 0.05 && actor.target_d == actor.home_d) {
    actor.overtaking = false;
  }
  // It brakes for what is ahead like anyone (IDM), with a short headway.
  return idm_acceleration(std::abs(actor.speed), actor.desired_speed, leader.gap, std::abs(actor.speed) - leader.speed,
                          0.5);
}

void step_actor(World& world, Actor& actor, double dt) {
  apply_actor_script(world, actor);
  if (!actor.drives) {
    actor.s += actor.speed * dt;
    return;
  }
  const bool forward = !actor.oncoming;
  const Leader leader = leader_of(world, actor.s, actor.d, actor.length, actor.width, &actor, true, forward);
  double acceleration = 0.0;
  if (is_emergency_vehicle(actor.kind) && actor.lights_on && forward) {
    acceleration = emergency_acceleration(world, actor, leader);
  } else {
    acceleration =
        idm_acceleration(std::abs(actor.speed), std::min(actor.desired_speed, curve_speed_limit(world.road, actor.s)),
                         leader.gap, std::abs(actor.speed) - leader.speed);
    // Traffic merges out of a closed lane ahead when the next lane is free.
    for (const LaneClosure& closure : world.closures) {
      const double centre = world.road.forward_lane_centre(closure.lane);
      const double ahead = closure.start_s - actor.s;
      if (!forward || std::abs(actor.d - centre) > 0.5 * world.road.lane_width() || ahead < -5.0 || ahead > 80.0)
        continue;
      const int open = closure.lane == 0 ? 1 : closure.lane - 1;
      const double open_d = world.road.forward_lane_centre(open);
      if (lane_is_free(world, actor.s, open_d, actor.length, &actor, 5.0)) actor.target_d = open_d;
    }
  }
  acceleration = std::clamp(acceleration, -kHardestBraking, kMaxAcceleration);
  const double speed = std::max(0.0, std::abs(actor.speed) + acceleration * dt);
  actor.speed = (forward ? 1.0 : -1.0) * speed;
  actor.s += actor.speed * dt;
  // Lane changes at about 1 m/s sideways.
  actor.d += std::clamp(actor.target_d - actor.d, -1.0 * dt, 1.0 * dt);
}

}  // namespace

double idm_acceleration(double speed, double desired, double gap, double closing_speed, double time_headway) noexcept {
  constexpr double kMinimumGap = 2.5;
  const double kTimeHeadway = time_headway;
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
