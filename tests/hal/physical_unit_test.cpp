// Physical units: the spellings DBC files use convert to SI by the right
// factor, whatever their case, spacing or degree-sign encoding; a unit of
// another dimension, an unknown unit and no unit convert to nothing.
#include "lsre/hal/physical_unit.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace lsre::hal {
namespace {

double factor(PhysicalDimension dimension, std::string_view unit) {
  const std::optional<double> result = factor_to_si(dimension, unit);
  EXPECT_TRUE(result.has_value()) << unit;
  return result.value_or(0.0);
}

TEST(PhysicalUnit, TheUnitsOfVehicleBusesConvertToSi) {
  constexpr double kDegree = std::numbers::pi / 180.0;
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::speed, "m/s"), 1.0);
  EXPECT_DOUBLE_EQ(36.0 * factor(PhysicalDimension::speed, "km/h"), 10.0);
  EXPECT_DOUBLE_EQ(36.0 * factor(PhysicalDimension::speed, "kph"), 10.0);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::speed, "mph"), 0.44704);
  EXPECT_NEAR(factor(PhysicalDimension::speed, "kn"), 0.514444, 1e-6);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::acceleration, "m/s^2"), 1.0);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::acceleration, "m/s2"), 1.0);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::acceleration, "m/s\xC2\xB2"), 1.0);  // UTF-8 superscript two
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::acceleration, "g"), 9.80665);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::angular_rate, "rad/s"), 1.0);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::angular_rate, "deg/s"), kDegree);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::angular_rate, "\xC2\xB0/s"), kDegree);  // UTF-8 degree sign
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::angular_rate, "\xB0/s"), kDegree);      // Latin-1 degree sign
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::angle, "rad"), 1.0);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::angle, "deg"), kDegree);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::angle, "\xB0"), kDegree);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::angle, "Degrees"), kDegree);
}

TEST(PhysicalUnit, CaseAndSpacesDoNotMatter) {
  EXPECT_DOUBLE_EQ(36.0 * factor(PhysicalDimension::speed, "KM/H"), 10.0);
  EXPECT_DOUBLE_EQ(36.0 * factor(PhysicalDimension::speed, " km / h "), 10.0);
  EXPECT_DOUBLE_EQ(factor(PhysicalDimension::speed, "M/S"), 1.0);
}

TEST(PhysicalUnit, AnotherDimensionAnUnknownUnitOrNoUnitConvertsToNothing) {
  EXPECT_FALSE(factor_to_si(PhysicalDimension::speed, "rad").has_value());
  EXPECT_FALSE(factor_to_si(PhysicalDimension::angle, "deg/s").has_value());
  EXPECT_FALSE(factor_to_si(PhysicalDimension::angular_rate, "deg").has_value());
  EXPECT_FALSE(factor_to_si(PhysicalDimension::acceleration, "m/s").has_value());
  EXPECT_FALSE(factor_to_si(PhysicalDimension::speed, "furlong/fortnight").has_value());
  EXPECT_FALSE(factor_to_si(PhysicalDimension::speed, "").has_value());
  EXPECT_FALSE(factor_to_si(PhysicalDimension::speed, "   ").has_value());
  EXPECT_FALSE(factor_to_si(PhysicalDimension::speed, "km/h but much longer than any unit").has_value());
  EXPECT_EQ(dimension_of("rad"), PhysicalDimension::angle);
  EXPECT_EQ(dimension_of("Km/H"), PhysicalDimension::speed);
  EXPECT_FALSE(dimension_of("degC").has_value());
}

TEST(PhysicalUnit, ErrorMessagesListTheAcceptedUnits) {
  EXPECT_EQ(accepted_units(PhysicalDimension::speed), "m/s, km/h, mph, kn");
  EXPECT_EQ(accepted_units(PhysicalDimension::acceleration), "m/s^2, g");
  EXPECT_EQ(accepted_units(PhysicalDimension::angular_rate), "rad/s, deg/s");
  EXPECT_EQ(accepted_units(PhysicalDimension::angle), "rad, deg");
  EXPECT_EQ(si_unit(PhysicalDimension::acceleration), "m/s^2");
}

}  // namespace
}  // namespace lsre::hal
