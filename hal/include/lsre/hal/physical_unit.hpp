// Physical units as DBC files write them ("km/h", "deg", "m/s^2", "°/s"):
// which dimension a unit text measures and the factor that turns a value in it
// into the SI unit lsre's model was trained with. Unit texts are compared
// without case or spaces, and the degree sign is read in UTF-8 and in
// Latin-1, as DBC files come in both.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace lsre::hal {

/// What a quantity measures; each has one SI unit.
enum class PhysicalDimension {
  speed,         ///< m/s
  acceleration,  ///< m/s^2
  angular_rate,  ///< rad/s
  angle,         ///< rad
};

/// The SI unit of `dimension`, as lsre writes it: "m/s", "m/s^2", "rad/s", "rad".
[[nodiscard]] std::string_view si_unit(PhysicalDimension dimension) noexcept;

/// The dimension's name in messages: "a speed", "an angle", ...
[[nodiscard]] std::string_view dimension_name(PhysicalDimension dimension) noexcept;

/// The factor from `unit` to the SI unit of `dimension` (km/h to m/s: 1/3.6),
/// or nothing when `unit` is not a unit of that dimension lsre knows.
[[nodiscard]] std::optional<double> factor_to_si(PhysicalDimension dimension, std::string_view unit) noexcept;

/// The dimension `unit` measures, if it is any unit lsre knows (to say what a
/// refused unit is: "rad" given for a speed is an angle).
[[nodiscard]] std::optional<PhysicalDimension> dimension_of(std::string_view unit) noexcept;

/// The unit texts accepted for `dimension`, for error messages: "m/s, km/h, mph, kn".
[[nodiscard]] std::string accepted_units(PhysicalDimension dimension);

}  // namespace lsre::hal
