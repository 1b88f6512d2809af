// The scenarios of the paper (section V.A) and normal driving, each in two
// variants that look different (indist / fewshot: other vehicles, colours,
// road layout, time of day), built deterministically from a seed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "lsre/sim/world.hpp"

namespace lsre::sim {

enum class Scenario : std::uint8_t { emergency_vehicle, construction_zone, school_bus, normal };
enum class Variant : std::uint8_t { indist, fewshot };

[[nodiscard]] std::string_view scenario_name(Scenario scenario) noexcept;
[[nodiscard]] std::string_view variant_name(Variant variant) noexcept;
[[nodiscard]] std::optional<Scenario> scenario_named(std::string_view name) noexcept;
[[nodiscard]] std::optional<Variant> variant_named(std::string_view name) noexcept;

/// How the ego drives: as the scenario scripts it (complying late or never,
/// as the evaluation's clips have it), or varied for the world model's drives:
/// complying at other moments or not at all, and stretches of constant
/// commands (braking gently or hard, steering right, holding speed) with or
/// without a hazard, so that it sees what each of the monitor's plans does.
enum class EgoDriving : std::uint8_t { scripted, varied };

[[nodiscard]] std::string_view ego_driving_name(EgoDriving driving) noexcept;
[[nodiscard]] std::optional<EgoDriving> ego_driving_named(std::string_view name) noexcept;

struct ClipSpec {
  Scenario scenario = Scenario::normal;
  Variant variant = Variant::indist;
  std::uint64_t seed = 1;
  double duration_s = 10.0;
  EgoDriving ego_driving = EgoDriving::scripted;
};

/// The clip's world at time 0, its script included.
[[nodiscard]] World build_world(const ClipSpec& spec);

/// A small deterministic generator (splitmix64), the same on every platform,
/// unlike std's distributions.
class Random {
 public:
  explicit Random(std::uint64_t seed) noexcept : state_(seed) {}
  std::uint64_t next() noexcept;
  double uniform(double low, double high) noexcept;
  int integer(int low, int high) noexcept;  ///< inclusive
  bool chance(double probability) noexcept { return uniform(0.0, 1.0) < probability; }
  double normal() noexcept;  ///< standard normal (Box-Muller)

 private:
  std::uint64_t state_;
};

}  // namespace lsre::sim
