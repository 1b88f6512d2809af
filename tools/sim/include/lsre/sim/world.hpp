// The simulated world at one instant: the road, the ego vehicle, the other
// road users and objects, lane closures, and the light and weather. Plain
// data; dynamics.hpp moves it, rules.hpp judges it, renderer.hpp draws it.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "lsre/sim/road.hpp"

namespace lsre::sim {

struct Colour {
  double r = 0.5, g = 0.5, b = 0.5;  ///< 0..1
};

enum class ActorKind : std::uint8_t {
  car,
  van,
  truck,
  bus,
  school_bus,
  ambulance,
  fire_truck,
  police_car,
  cone,
  barrel,
  arrow_board,
  building,
};

[[nodiscard]] bool is_emergency_vehicle(ActorKind kind) noexcept;

/// Something on or beside the road, in road coordinates.
struct Actor {
  ActorKind kind = ActorKind::car;
  double s = 0.0;
  double d = 0.0;
  double speed = 0.0;     ///< along the road; negative for oncoming traffic
  bool oncoming = false;  ///< faces against s
  double length = 4.5, width = 1.8, height = 1.5;
  Colour body;
  Colour stripe;  ///< a band along the side (livery, the school bus's black line)
  bool has_stripe = false;
  bool lights_on = false;     ///< emergency light bar, or the school bus's red warning lights, flashing
  bool stop_arm_out = false;  ///< school bus
  // behaviour
  bool drives = false;  ///< follows its lane with IDM; otherwise it keeps its speed
  double desired_speed = 0.0;
  double target_d = 0.0;
  bool overtaking = false;  ///< an emergency vehicle passing: it returns to home_d after
  double home_d = 0.0;
  // scripted changes (clip time in seconds; infinity: never)
  double lights_on_from = std::numeric_limits<double>::infinity();
  double lights_off_from = std::numeric_limits<double>::infinity();
  double stop_from = std::numeric_limits<double>::infinity();    ///< brakes to a stop from here
  double depart_from = std::numeric_limits<double>::infinity();  ///< drives off again (arm in, lights off)
};

/// A lane closed by a work zone: the taper starts at start_s and the lane stays closed to end_s.
struct LaneClosure {
  int lane = 0;  ///< forward lane
  double start_s = 0.0;
  double end_s = 0.0;
};

enum class TimeOfDay : std::uint8_t { day, dusk, night };

struct Lighting {
  TimeOfDay time_of_day = TimeOfDay::day;
  double fog = 0.0;          ///< 0..1: contrast lost with distance
  double rain = 0.0;         ///< 0..1: noise and streaks
  double exposure = 1.0;     ///< gain; drifts slowly during a clip
  double noise_sigma = 2.0;  ///< camera noise, in 0..255 levels
};

/// What the ego does about a hazard, when the clip's script makes it comply (late).
enum class ComplyAction : std::uint8_t { none, yield_right_and_slow, merge, stop };

/// Commands that replace the ego's driver (a counterfactual branch's plan, plan_branch.hpp).
struct EgoCommands {
  double acceleration = 0.0;  ///< m/s^2
  double steering = 0.0;      ///< road-wheel angle, radians
};

/// A stretch of a varied drive (EgoDriving::varied) where the ego follows
/// constant commands instead of its driver; NaN holds the command it had when
/// the stretch began.
struct EgoEpisode {
  double start_time = 0.0;
  double end_time = 0.0;
  double acceleration = std::numeric_limits<double>::quiet_NaN();
  double steering = std::numeric_limits<double>::quiet_NaN();
};

struct Ego {
  double s = 0.0;
  double d = 0.0;
  double heading_offset = 0.0;  ///< relative to the road's heading
  double speed = 12.0;
  double acceleration = 0.0;
  double steering = 0.0;  ///< road-wheel angle, radians
  double yaw_rate = 0.0;
  double acceleration_command = 0.0;
  double steering_command = 0.0;
  double desired_speed = 13.0;
  double target_d = 0.0;
  // the script
  ComplyAction comply_action = ComplyAction::none;
  double comply_time = std::numeric_limits<double>::infinity();  ///< complies from this clip time ...
  double comply_s = std::numeric_limits<double>::infinity();     ///< ... or from this road position
  int merge_lane = 0;
  /// When set, the ego follows these commands instead of its driver: no
  /// lane keeping, no car following, no script.
  std::optional<EgoCommands> plan;
  /// Episodes still to come, by start time; the one under way set `plan` and
  /// ends at `episode_end` (or earlier, when a vehicle ahead comes close).
  std::vector<EgoEpisode> episodes;
  bool plan_from_episode = false;
  double episode_end = 0.0;
  static constexpr double kWheelbase = 2.8;
  static constexpr double kLength = 4.6;
  static constexpr double kWidth = 1.9;
};

struct World {
  World(Road road_in) : road(std::move(road_in)) {}
  Road road;
  Ego ego;
  std::vector<Actor> actors;
  std::vector<LaneClosure> closures;
  Lighting lighting;
  double time = 0.0;  ///< seconds since the clip started
};

}  // namespace lsre::sim
