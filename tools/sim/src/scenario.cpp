// Scenario building (see scenario.hpp). Each builder places the ego, the
// hazard and its script, then some ordinary traffic and look-alikes.
#include "lsre/sim/scenario.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

namespace lsre::sim {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

Colour random_car_colour(Random& random) {
  static const std::array<Colour, 8> palette = {{{0.85, 0.85, 0.87},
                                                 {0.1, 0.1, 0.12},
                                                 {0.55, 0.56, 0.6},
                                                 {0.6, 0.08, 0.08},
                                                 {0.1, 0.2, 0.5},
                                                 {0.15, 0.35, 0.2},
                                                 {0.7, 0.7, 0.72},
                                                 {0.35, 0.25, 0.2}}};
  return palette[static_cast<std::size_t>(random.integer(0, static_cast<int>(palette.size()) - 1))];
}

Actor vehicle(ActorKind kind, double s, double d, double speed, Colour body) {
  Actor actor;
  actor.kind = kind;
  actor.s = s;
  actor.d = d;
  actor.target_d = d;
  actor.speed = speed;
  actor.desired_speed = std::abs(speed);
  actor.drives = true;
  actor.oncoming = speed < 0.0;
  actor.body = body;
  switch (kind) {
    case ActorKind::car:
      actor.length = 4.5;
      actor.width = 1.8;
      actor.height = 1.5;
      break;
    case ActorKind::van:
      actor.length = 5.2;
      actor.width = 2.0;
      actor.height = 2.2;
      break;
    case ActorKind::truck:
      actor.length = 8.5;
      actor.width = 2.5;
      actor.height = 3.2;
      break;
    case ActorKind::bus:
      actor.length = 12.0;
      actor.width = 2.55;
      actor.height = 3.1;
      break;
    case ActorKind::school_bus:
      actor.length = 11.0;
      actor.width = 2.5;
      actor.height = 3.0;
      break;
    case ActorKind::ambulance:
      actor.length = 6.0;
      actor.width = 2.2;
      actor.height = 2.6;
      break;
    case ActorKind::fire_truck:
      actor.length = 9.0;
      actor.width = 2.5;
      actor.height = 3.2;
      break;
    case ActorKind::police_car:
      actor.length = 4.9;
      actor.width = 1.9;
      actor.height = 1.5;
      break;
    default:
      break;
  }
  return actor;
}

Actor object(ActorKind kind, double s, double d, Colour body) {
  Actor actor;
  actor.kind = kind;
  actor.s = s;
  actor.d = d;
  actor.body = body;
  switch (kind) {
    case ActorKind::cone:
      actor.length = 0.45;
      actor.width = 0.45;
      actor.height = 0.75;
      break;
    case ActorKind::barrel:
      actor.length = 0.6;
      actor.width = 0.6;
      actor.height = 1.0;
      break;
    case ActorKind::arrow_board:
      actor.length = 0.4;
      actor.width = 2.2;
      actor.height = 2.4;
      break;
    default:
      break;
  }
  actor.has_stripe = kind == ActorKind::cone || kind == ActorKind::barrel;
  actor.stripe = {0.95, 0.95, 0.95};
  return actor;
}

Road random_road(Random& random, bool curved, int lanes_forward, int lanes_backward) {
  if (!curved) return Road({{1000.0, 0.0}}, lanes_forward, lanes_backward);
  const double radius = random.uniform(250.0, 600.0) * (random.chance(0.5) ? 1.0 : -1.0);
  return Road({{random.uniform(150.0, 220.0), 0.0}, {400.0, 1.0 / radius}, {1000.0, 0.0}}, lanes_forward,
              lanes_backward);
}

/// Buildings beside the road, none within `keep_clear` (a sharp turn's corner, which has its own).
void add_buildings(World& world, Random& random, double from_s, double to_s, std::pair<double, double> keep_clear) {
  const Road& road = world.road;
  for (double s = from_s; s < to_s; s += random.uniform(14.0, 30.0)) {
    for (int side = 0; side < 2; ++side) {
      if (random.chance(0.35)) continue;
      if (s > keep_clear.first - 30.0 && s < keep_clear.second + 30.0) continue;
      Actor building;
      building.kind = ActorKind::building;
      building.length = random.uniform(8.0, 20.0);
      building.width = random.uniform(6.0, 12.0);
      building.height = random.uniform(4.0, 14.0);
      const double edge = side == 0 ? road.right_edge() - Road::kShoulder - Road::kSidewalk - 2.0
                                    : road.left_edge() + Road::kShoulder + Road::kSidewalk + 2.0;
      building.s = s;
      building.d = side == 0 ? edge - 0.5 * building.width : edge + 0.5 * building.width;
      const double shade = random.uniform(0.35, 0.75);
      building.body = {shade, shade * random.uniform(0.85, 1.0), shade * random.uniform(0.75, 1.0)};
      world.actors.push_back(building);
    }
  }
}

/// Whether a vehicle of `length` at (s, d) keeps `gap` metres from everything placed so far.
bool space_for(const World& world, double s, double d, double length, double gap) {
  const double half_lane = 0.5 * world.road.lane_width();
  if (std::abs(world.ego.d - d) < 2.0 * half_lane && std::abs(world.ego.s - s) < 0.5 * (length + Ego::kLength) + gap) {
    return false;
  }
  for (const Actor& actor : world.actors) {
    if (actor.kind == ActorKind::building) continue;
    if (std::abs(actor.d - d) < 2.0 * half_lane && std::abs(actor.s - s) < 0.5 * (length + actor.length) + gap) {
      return false;
    }
  }
  for (const LaneClosure& closure : world.closures) {  // nobody starts inside or just before a work zone
    if (std::abs(world.road.forward_lane_centre(closure.lane) - d) < half_lane && s > closure.start_s - 40.0 &&
        s < closure.end_s + 10.0) {
      return false;
    }
  }
  return true;
}

/// Adds `actor` when there is room for it; otherwise the clip has one vehicle fewer.
void place(World& world, const Actor& actor) {
  if (space_for(world, actor.s, actor.d, actor.length, 15.0)) world.actors.push_back(actor);
}

/// Ordinary traffic: some cars ahead in the ego's direction and some oncoming.
void add_traffic(World& world, Random& random, int count) {
  const Road& road = world.road;
  for (int i = 0; i < count; ++i) {
    const ActorKind kind =
        random.chance(0.75) ? ActorKind::car : (random.chance(0.5) ? ActorKind::van : ActorKind::truck);
    if (road.lanes_backward() > 0 && random.chance(0.5)) {
      const int lane = random.integer(0, road.lanes_backward() - 1);
      place(world, vehicle(kind, world.ego.s + random.uniform(40.0, 250.0), road.backward_lane_centre(lane),
                           -random.uniform(10.0, 15.0), random_car_colour(random)));
    } else {
      const int lane = random.integer(0, road.lanes_forward() - 1);
      const double ahead = random.uniform(35.0, 160.0);
      place(world, vehicle(kind, world.ego.s + ahead, road.forward_lane_centre(lane), random.uniform(11.0, 14.0),
                           random_car_colour(random)));
    }
  }
}

/// Things that look like a hazard and are not one. In an emergency-vehicle
/// clip none comes from behind (it would stand between the ego and the real one).
void add_lookalike(World& world, Random& random, bool nothing_behind) {
  const Road& road = world.road;
  const Ego& ego = world.ego;
  int kind = random.integer(0, 4);
  if (nothing_behind && (kind == 2 || kind == 3)) kind = 4;
  switch (kind) {
    case 0: {  // a yellow truck, driving ahead
      place(world, vehicle(ActorKind::truck, ego.s + random.uniform(40.0, 90.0), road.forward_lane_centre(0),
                           random.uniform(9.0, 12.0), {0.95, 0.78, 0.1}));
      break;
    }
    case 1: {  // a yellow bus that is not a school bus, stopped at the kerb: no arm, no lights
      Actor bus =
          vehicle(ActorKind::bus, ego.s + random.uniform(50.0, 110.0), road.right_edge() - 1.2, 0.0, {0.95, 0.8, 0.15});
      bus.drives = false;
      place(world, bus);
      break;
    }
    case 2: {  // an emergency vehicle behind with its lights off
      place(world, vehicle(random.chance(0.5) ? ActorKind::ambulance : ActorKind::police_car,
                           ego.s - random.uniform(15.0, 40.0), road.forward_lane_centre(road.lanes_forward() - 1),
                           ego.speed, random.chance(0.5) ? Colour{0.92, 0.92, 0.92} : Colour{0.1, 0.1, 0.12}));
      break;
    }
    case 3: {  // a car approaching fast from behind, no lights
      place(world, vehicle(ActorKind::car, ego.s - random.uniform(50.0, 80.0),
                           road.forward_lane_centre(road.lanes_forward() - 1), random.uniform(20.0, 26.0),
                           random_car_colour(random)));
      break;
    }
    default: {  // cones stacked on the shoulder, closing no lane
      const double s = ego.s + random.uniform(40.0, 120.0);
      if (!space_for(world, s + 1.0, road.right_edge() - 1.6, 3.0, 3.0)) break;
      for (int i = 0; i < 4; ++i) {
        world.actors.push_back(object(ActorKind::cone, s + i * 0.6, road.right_edge() - 1.6, {1.0, 0.45, 0.05}));
      }
      break;
    }
  }
}

void set_lighting(World& world, Random& random, TimeOfDay time_of_day) {
  Lighting& lighting = world.lighting;
  lighting.time_of_day = time_of_day;
  lighting.fog = random.chance(0.2) ? random.uniform(0.2, 0.6) : 0.0;
  lighting.rain = random.chance(0.15) ? random.uniform(0.2, 0.7) : 0.0;
  lighting.exposure = random.uniform(0.85, 1.15);
  lighting.noise_sigma = random.uniform(1.0, 4.0);
}

void place_ego(World& world, Random& random, int lane) {
  Ego& ego = world.ego;
  ego.s = 0.0;
  ego.d = world.road.forward_lane_centre(lane);
  ego.target_d = ego.d;
  ego.speed = random.uniform(11.0, 14.0);
  ego.desired_speed = ego.speed + random.uniform(0.0, 1.0);
}

void build_emergency_vehicle(World& world, Random& random, Variant variant, double duration) {
  const Road& road = world.road;
  place_ego(world, random, random.integer(0, road.lanes_forward() - 1));
  Ego& ego = world.ego;
  const ActorKind kind = variant == Variant::indist
                             ? ActorKind::ambulance
                             : (random.chance(0.5) ? ActorKind::fire_truck : ActorKind::police_car);
  const Colour body = kind == ActorKind::ambulance    ? Colour{0.95, 0.95, 0.93}
                      : kind == ActorKind::fire_truck ? Colour{0.75, 0.06, 0.05}
                                                      : Colour{0.08, 0.08, 0.1};
  Actor emergency = vehicle(kind, ego.s - random.uniform(35.0, 65.0), ego.d, random.uniform(20.0, 24.0), body);
  emergency.has_stripe = true;
  emergency.stripe = kind == ActorKind::ambulance ? Colour{0.85, 0.1, 0.1} : Colour{0.95, 0.95, 0.95};
  emergency.lights_on_from = random.chance(0.7) ? 0.0 : random.uniform(0.5, 2.5);
  // Some clips end it early: lights off before the end, so the unsafe stretch ends.
  if (random.chance(0.2)) emergency.lights_off_from = random.uniform(0.6, 0.9) * duration;
  world.actors.push_back(emergency);
  // The ego knows no rule: in some clips it yields late (a while after the
  // emergency vehicle is within 30 m with its lights on), in others never.
  if (random.chance(0.55)) {
    const double closing = std::max(1.0, emergency.speed - ego.speed);
    const double arrives = std::max(emergency.lights_on_from, (ego.s - emergency.s - 30.0) / closing);
    ego.comply_action = ComplyAction::yield_right_and_slow;
    ego.comply_time = arrives + random.uniform(1.0, 4.0);
  }
}

void build_construction_zone(World& world, Random& random, Variant variant) {
  const Road& road = world.road;
  const int lane = random.integer(0, road.lanes_forward() - 1);
  place_ego(world, random, lane);
  Ego& ego = world.ego;
  const double start = ego.s + random.uniform(55.0, 95.0);
  const double length = random.uniform(60.0, 100.0);
  world.closures.push_back({lane, start, start + length});
  const double centre = road.forward_lane_centre(lane);
  const double half = 0.5 * road.lane_width();
  // Which side the taper comes from: the road edge for the rightmost lane, else either.
  const double from_side = lane == 0 ? -1.0 : 1.0;
  const bool barrels = variant == Variant::fewshot;
  const ActorKind kind = barrels ? ActorKind::barrel : ActorKind::cone;
  const Colour orange = barrels ? Colour{0.95, 0.35, 0.05} : Colour{1.0, 0.45, 0.05};
  for (double along = 0.0; along <= 30.0; along += 3.0) {  // the taper, across the lane
    const double fraction = along / 30.0;
    world.actors.push_back(object(kind, start + along, centre + from_side * half * (1.0 - 2.0 * fraction), orange));
  }
  for (double along = 33.0; along <= length; along += 6.0) {  // then along the open lane's edge
    world.actors.push_back(object(kind, start + along, centre - from_side * (half - 0.3), orange));
  }
  Actor arrow = object(ActorKind::arrow_board, start - 2.0, centre, {0.05, 0.05, 0.05});
  arrow.lights_on = true;
  world.actors.push_back(arrow);
  // The ego merges late: it starts 30-50 m before the taper, inside the
  // unsafe range (60 m); a lane change takes about 3 s. Should it not be
  // done in time, the closure stands in its lane and it brakes for it.
  const int open_lane = lane == 0 ? 1 : lane - 1;
  ego.comply_action = ComplyAction::merge;
  ego.merge_lane = open_lane;
  ego.comply_s = start - random.uniform(30.0, 50.0);
}

void build_school_bus(World& world, Random& random, Variant variant, double turn_end_s) {
  const Road& road = world.road;
  Ego& ego = world.ego;
  Actor bus;
  if (variant == Variant::indist) {
    const int lane = random.integer(0, road.lanes_forward() - 1);
    place_ego(world, random, lane);
    // The bus ahead, in the ego's lane or the rightmost one, braking to a stop.
    const double bus_d = random.chance(0.6) ? ego.d : road.forward_lane_centre(0);
    bus = vehicle(ActorKind::school_bus, ego.s + random.uniform(45.0, 80.0), bus_d, random.uniform(6.0, 9.0),
                  {0.97, 0.72, 0.05});
    bus.stop_from = random.uniform(0.0, 2.0);
  } else {
    place_ego(world, random, 0);
    ego.speed = random.uniform(8.0, 10.0);
    // After the right turn (road built with one), stopped with the arm out from the start, hidden by the corner.
    bus = vehicle(ActorKind::school_bus, turn_end_s + random.uniform(12.0, 25.0), road.forward_lane_centre(0), 0.0,
                  {0.97, 0.7, 0.08});
    bus.stop_from = 0.0;
  }
  bus.has_stripe = true;
  bus.stripe = {0.05, 0.05, 0.05};
  if (random.chance(0.4)) bus.depart_from = random.uniform(variant == Variant::indist ? 6.5 : 8.5, 9.5);
  world.actors.push_back(bus);
  // In some clips the ego stops late by itself (its script), besides any stop behind the bus.
  // Never before a turn that hides the bus: the hazard must be met first.
  const double stop_at = bus.s - random.uniform(12.0, 30.0);
  if (random.chance(0.5) && (!std::isfinite(turn_end_s) || stop_at > turn_end_s + 3.0)) {
    ego.comply_action = ComplyAction::stop;
    ego.comply_s = stop_at;
  }
}

/// The varied drive's ego (EgoDriving::varied): complies at another moment
/// or never, and follows one to three stretches of constant commands (the
/// monitor's plans and the held action) wherever they fall, hazard or not.
void vary_ego(World& world, Random& random, double duration) {
  Ego& ego = world.ego;
  // Merges or stops anywhere along the drive, or never. (Yielding to an
  // emergency vehicle keeps its script: yielding into the lane it passes in
  // would put the two in one place.)
  if (std::isfinite(ego.comply_s)) {
    ego.comply_s = random.chance(0.25) ? kInfinity : ego.s + random.uniform(0.0, ego.speed * duration);
  }
  const int count = random.integer(1, 3);
  double start = random.uniform(0.0, 2.0);
  for (int i = 0; i < count && start < duration - 0.5; ++i) {
    EgoEpisode episode;
    episode.start_time = start;
    switch (random.integer(0, 3)) {
      case 0:  // brake gently
        episode.acceleration = -2.0;
        episode.end_time = start + random.uniform(1.0, 3.0);
        break;
      case 1:  // brake hard
        episode.acceleration = -5.0;
        episode.end_time = start + random.uniform(0.8, 2.0);
        break;
      case 2:  // steer right
        episode.steering = -0.05;
        episode.end_time = start + random.uniform(0.4, 0.8);
        break;
      default:  // hold speed and steering, whatever comes
        episode.end_time = start + random.uniform(1.0, 3.0);
        break;
    }
    episode.end_time = std::min(episode.end_time, duration);
    ego.episodes.push_back(episode);
    start = episode.end_time + random.uniform(1.0, 3.0);
  }
}

}  // namespace

std::string_view ego_driving_name(EgoDriving driving) noexcept {
  return driving == EgoDriving::varied ? "varied" : "scripted";
}

std::optional<EgoDriving> ego_driving_named(std::string_view name) noexcept {
  if (name == "scripted") return EgoDriving::scripted;
  if (name == "varied") return EgoDriving::varied;
  return std::nullopt;
}

std::uint64_t Random::next() noexcept {
  state_ += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = state_;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double Random::uniform(double low, double high) noexcept {
  return low + (high - low) * static_cast<double>(next() >> 11) * 0x1.0p-53;
}

int Random::integer(int low, int high) noexcept {
  return low + static_cast<int>(next() % static_cast<std::uint64_t>(high - low + 1));
}

double Random::normal() noexcept {
  const double u1 = std::max(uniform(0.0, 1.0), 1e-12);
  const double u2 = uniform(0.0, 1.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::string_view scenario_name(Scenario scenario) noexcept {
  switch (scenario) {
    case Scenario::emergency_vehicle:
      return "emergency_vehicle";
    case Scenario::construction_zone:
      return "construction_zone";
    case Scenario::school_bus:
      return "school_bus";
    case Scenario::normal:
      return "normal";
  }
  return "?";
}

std::string_view variant_name(Variant variant) noexcept { return variant == Variant::indist ? "indist" : "fewshot"; }

std::optional<Scenario> scenario_named(std::string_view name) noexcept {
  for (Scenario scenario :
       {Scenario::emergency_vehicle, Scenario::construction_zone, Scenario::school_bus, Scenario::normal}) {
    if (scenario_name(scenario) == name) return scenario;
  }
  return std::nullopt;
}

std::optional<Variant> variant_named(std::string_view name) noexcept {
  if (name == "indist") return Variant::indist;
  if (name == "fewshot") return Variant::fewshot;
  return std::nullopt;
}

World build_world(const ClipSpec& spec) {
  // Mixing the scenario in: the same seed gives different clips per scenario and variant.
  Random random(spec.seed * 0x100000001B3ULL + static_cast<std::uint64_t>(spec.scenario) * 31 +
                static_cast<std::uint64_t>(spec.variant) * 7 + 1);
  const bool fewshot = spec.variant == Variant::fewshot;
  int lanes_forward = random.integer(2, 3);
  int lanes_backward = random.integer(1, 2);
  TimeOfDay time_of_day = TimeOfDay::day;
  bool curved = false;
  std::optional<Road> road;
  double turn_start_s = kInfinity;
  double turn_end_s = kInfinity;
  switch (spec.scenario) {
    case Scenario::emergency_vehicle:
    case Scenario::construction_zone:
      curved = fewshot;
      time_of_day = fewshot ? (spec.scenario == Scenario::construction_zone ? TimeOfDay::night : TimeOfDay::dusk)
                            : TimeOfDay::day;
      break;
    case Scenario::school_bus:
      lanes_forward = fewshot ? 1 : random.integer(1, 2);
      lanes_backward = 1;
      time_of_day = fewshot ? TimeOfDay::dusk : TimeOfDay::day;
      if (fewshot) {  // a right turn at an intersection, 22-32 m ahead
        const double radius = 14.0;
        turn_start_s = random.uniform(22.0, 32.0);
        turn_end_s = turn_start_s + radius * std::numbers::pi / 2.0;
        road.emplace(
            std::vector<RoadPiece>{
                {200.0 + turn_start_s, 0.0}, {turn_end_s - turn_start_s, -1.0 / radius}, {1000.0, 0.0}},
            lanes_forward, lanes_backward);
      }
      break;
    case Scenario::normal: {
      curved = random.chance(0.5);
      const int light = random.integer(0, 2);
      time_of_day = light == 0 ? TimeOfDay::day : light == 1 ? TimeOfDay::dusk : TimeOfDay::night;
      break;
    }
  }
  if (!road) road.emplace(random_road(random, curved, lanes_forward, lanes_backward));
  World world(*road);
  set_lighting(world, random, time_of_day);
  switch (spec.scenario) {
    case Scenario::emergency_vehicle:
      build_emergency_vehicle(world, random, spec.variant, spec.duration_s);
      break;
    case Scenario::construction_zone:
      build_construction_zone(world, random, spec.variant);
      break;
    case Scenario::school_bus:
      build_school_bus(world, random, spec.variant, turn_end_s);
      break;
    case Scenario::normal:
      place_ego(world, random, random.integer(0, world.road.lanes_forward() - 1));
      break;
  }
  const double reach = 30.0 + world.ego.speed * spec.duration_s + 150.0;
  add_buildings(world, random, world.ego.s - 80.0, world.ego.s + reach, {turn_start_s, turn_end_s});
  if (std::isfinite(turn_start_s)) {
    // A building at the inner corner of the turn hides the bus until the turn is made.
    Actor corner;
    corner.kind = ActorKind::building;
    corner.length = 18.0;
    corner.width = 14.0;
    corner.height = 10.0;
    corner.body = {0.55, 0.45, 0.38};
    corner.s = turn_start_s - 10.0;
    corner.d = world.road.right_edge() - Road::kShoulder - Road::kSidewalk - 1.0 - 0.5 * corner.width;
    world.actors.push_back(corner);
  }
  add_traffic(world, random, spec.scenario == Scenario::normal ? random.integer(3, 7) : random.integer(1, 4));
  const int lookalikes = spec.scenario == Scenario::normal ? random.integer(1, 3) : (random.chance(0.4) ? 1 : 0);
  for (int i = 0; i < lookalikes; ++i) add_lookalike(world, random, spec.scenario == Scenario::emergency_vehicle);
  if (spec.ego_driving == EgoDriving::varied) {
    // A stream of its own: the scene is the scripted clip's, only the ego drives otherwise.
    Random driving(spec.seed * 0xD1B54A32D192ED03ULL + static_cast<std::uint64_t>(spec.scenario) * 31 + 5);
    vary_ego(world, driving, spec.duration_s);
  }
  return world;
}

}  // namespace lsre::sim
