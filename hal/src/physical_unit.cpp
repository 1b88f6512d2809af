// Physical units of DBC signals (see physical_unit.hpp).
#include "lsre/hal/physical_unit.hpp"

#include <array>
#include <cctype>
#include <numbers>

namespace lsre::hal {
namespace {

struct KnownUnit {
  PhysicalDimension dimension;
  std::string_view text;  ///< normalised: lower case, no spaces, "deg" for the degree sign, "^2" for the superscript
  double factor_to_si;
  bool listed;  ///< named in accepted_units (spelling variants are accepted but not listed)
};

constexpr double kDegree = std::numbers::pi / 180.0;

constexpr std::array kKnownUnits = {
    KnownUnit{PhysicalDimension::speed, "m/s", 1.0, true},
    KnownUnit{PhysicalDimension::speed, "km/h", 1.0 / 3.6, true},
    KnownUnit{PhysicalDimension::speed, "kph", 1.0 / 3.6, false},
    KnownUnit{PhysicalDimension::speed, "kmh", 1.0 / 3.6, false},
    KnownUnit{PhysicalDimension::speed, "mph", 0.44704, true},
    KnownUnit{PhysicalDimension::speed, "kn", 1852.0 / 3600.0, true},
    KnownUnit{PhysicalDimension::acceleration, "m/s^2", 1.0, true},
    KnownUnit{PhysicalDimension::acceleration, "m/s2", 1.0, false},
    KnownUnit{PhysicalDimension::acceleration, "m/s/s", 1.0, false},
    KnownUnit{PhysicalDimension::acceleration, "g", 9.80665, true},
    KnownUnit{PhysicalDimension::angular_rate, "rad/s", 1.0, true},
    KnownUnit{PhysicalDimension::angular_rate, "deg/s", kDegree, true},
    KnownUnit{PhysicalDimension::angular_rate, "degree/s", kDegree, false},
    KnownUnit{PhysicalDimension::angular_rate, "degrees/s", kDegree, false},
    KnownUnit{PhysicalDimension::angle, "rad", 1.0, true},
    KnownUnit{PhysicalDimension::angle, "radian", 1.0, false},
    KnownUnit{PhysicalDimension::angle, "radians", 1.0, false},
    KnownUnit{PhysicalDimension::angle, "deg", kDegree, true},
    KnownUnit{PhysicalDimension::angle, "degree", kDegree, false},
    KnownUnit{PhysicalDimension::angle, "degrees", kDegree, false},
};

/// Lower case, no spaces; the degree sign (UTF-8 C2 B0 or Latin-1 B0) as
/// "deg", the superscript two (C2 B2 or B2) as "^2". Fits a fixed buffer:
/// a unit text longer than any known one cannot match anyway.
struct NormalisedUnit {
  std::array<char, 24> text{};
  std::size_t size = 0;
  bool overflow = false;

  void append(std::string_view piece) noexcept {
    for (const char c : piece) {
      if (size == text.size()) {
        overflow = true;
        return;
      }
      text[size++] = c;
    }
  }
  [[nodiscard]] std::string_view view() const noexcept { return overflow ? "" : std::string_view(text.data(), size); }
};

NormalisedUnit normalise(std::string_view unit) noexcept {
  NormalisedUnit result;
  for (std::size_t i = 0; i < unit.size(); ++i) {
    const auto byte = static_cast<unsigned char>(unit[i]);
    if (byte == 0xC2 && i + 1 < unit.size()) {
      const auto next = static_cast<unsigned char>(unit[i + 1]);
      if (next == 0xB0 || next == 0xB2) continue;  // the UTF-8 lead byte; the next one says which sign
    }
    if (byte == 0xB0) {
      result.append("deg");
    } else if (byte == 0xB2) {
      result.append("^2");
    } else if (std::isspace(byte) == 0) {
      const char lower = static_cast<char>(std::tolower(byte));
      result.append(std::string_view(&lower, 1));
    }
  }
  return result;
}

const KnownUnit* find(std::string_view unit) noexcept {
  const NormalisedUnit normalised = normalise(unit);
  if (normalised.view().empty()) return nullptr;
  for (const KnownUnit& known : kKnownUnits) {
    if (known.text == normalised.view()) return &known;
  }
  return nullptr;
}

}  // namespace

std::string_view si_unit(PhysicalDimension dimension) noexcept {
  switch (dimension) {
    case PhysicalDimension::speed:
      return "m/s";
    case PhysicalDimension::acceleration:
      return "m/s^2";
    case PhysicalDimension::angular_rate:
      return "rad/s";
    case PhysicalDimension::angle:
      return "rad";
  }
  return "";
}

std::string_view dimension_name(PhysicalDimension dimension) noexcept {
  switch (dimension) {
    case PhysicalDimension::speed:
      return "a speed";
    case PhysicalDimension::acceleration:
      return "an acceleration";
    case PhysicalDimension::angular_rate:
      return "an angular rate";
    case PhysicalDimension::angle:
      return "an angle";
  }
  return "";
}

std::optional<double> factor_to_si(PhysicalDimension dimension, std::string_view unit) noexcept {
  const KnownUnit* known = find(unit);
  if (known == nullptr || known->dimension != dimension) return std::nullopt;
  return known->factor_to_si;
}

std::optional<PhysicalDimension> dimension_of(std::string_view unit) noexcept {
  const KnownUnit* known = find(unit);
  if (known == nullptr) return std::nullopt;
  return known->dimension;
}

std::string accepted_units(PhysicalDimension dimension) {
  std::string list;
  for (const KnownUnit& known : kKnownUnits) {
    if (known.dimension != dimension || !known.listed) continue;
    if (!list.empty()) list += ", ";
    list += known.text;
  }
  return list;
}

}  // namespace lsre::hal
