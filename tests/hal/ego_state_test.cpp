// Ego state from CAN with config/ego.dbc: frames encoded by the DBC codec
// decode back into the state, stale and out-of-range quantities are flagged
// (never guessed), other frames are ignored, a bad mapping is refused, and
// decoding a frame allocates nothing.
#include "lsre/hal/ego_state.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "allocation_counter.hpp"

namespace lsre::hal {
namespace {

constexpr std::int64_t kMillisecond = 1'000'000;

class EgoStateTest : public ::testing::Test {
 protected:
  EgoStateTest()
      : database_(load_dbc(std::string(LSRE_CONFIG_DIR) + "/ego.dbc")), decoder_(database_, default_ego_mapping()) {}

  /// A frame of `message_name` with the given physical values, received at `time_ns`.
  CanFrame frame(const std::string& message_name, const std::vector<std::pair<std::string, double>>& values,
                 std::int64_t time_ns) {
    const DbcMessage& message = *database_.message(message_name);
    CanFrame result;
    result.id = message.id;
    result.length = static_cast<std::uint8_t>(message.length);
    result.timestamp_ns = time_ns;
    for (const auto& [signal, value] : values) {
      EXPECT_TRUE(encode(*message.signal(signal), value, std::span<std::uint8_t>(result.data.data(), result.length)))
          << signal;
    }
    return result;
  }

  void feed_all(std::int64_t time_ns) {
    decoder_.on_frame(
        frame("EgoMotion", {{"Speed", 12.5}, {"LongitudinalAcceleration", -1.25}, {"YawRate", 0.1}}, time_ns));
    decoder_.on_frame(frame("EgoSteering", {{"SteeringAngle", -0.05}}, time_ns));
    decoder_.on_frame(frame("EgoCommand", {{"AccelerationCommand", 0.5}, {"SteeringCommand", 0.02}}, time_ns));
  }

  DbcDatabase database_;
  EgoStateDecoder decoder_;
};

double value(const EgoState& state, EgoQuantity quantity) { return state.values[static_cast<std::size_t>(quantity)]; }

TEST_F(EgoStateTest, DecodesEveryQuantityWithItsTimestamp) {
  feed_all(1000 * kMillisecond);
  const EgoState state = decoder_.state().load();
  EXPECT_NEAR(value(state, EgoQuantity::speed), 12.5, 0.005);
  EXPECT_NEAR(value(state, EgoQuantity::acceleration), -1.25, 0.0005);
  EXPECT_NEAR(value(state, EgoQuantity::yaw_rate), 0.1, 0.00005);
  EXPECT_NEAR(value(state, EgoQuantity::steering), -0.05, 0.00005);
  EXPECT_NEAR(value(state, EgoQuantity::acceleration_command), 0.5, 0.0005);
  EXPECT_NEAR(value(state, EgoQuantity::steering_command), 0.02, 0.00005);
  for (std::int64_t received : state.received_ns) EXPECT_EQ(received, 1000 * kMillisecond);
  EXPECT_TRUE(check_ego_state(state, 1050 * kMillisecond, 100 * kMillisecond).ok());
}

TEST_F(EgoStateTest, QuantitiesNotReceivedInTimeAreStale) {
  EXPECT_EQ(check_ego_state(decoder_.state().load(), 1, 100 * kMillisecond).stale, 0b111111U) << "never received";
  feed_all(1000 * kMillisecond);
  decoder_.on_frame(frame("EgoSteering", {{"SteeringAngle", 0.0}}, 1150 * kMillisecond));
  const EgoCheck check = check_ego_state(decoder_.state().load(), 1160 * kMillisecond, 100 * kMillisecond);
  const std::uint32_t steering_bit = 1U << static_cast<int>(EgoQuantity::steering);
  EXPECT_EQ(check.stale, 0b111111U & ~steering_bit) << "only the steering frame is recent";
}

TEST_F(EgoStateTest, AValueOutsideItsRangeIsFlaggedAndNotUsed) {
  feed_all(1000 * kMillisecond);
  CanFrame wild =
      frame("EgoMotion", {{"Speed", 12.5}, {"LongitudinalAcceleration", 0.0}, {"YawRate", 0.0}}, 1010 * kMillisecond);
  wild.data[0] = 0xFF;  // raw speed 0xFFFF: 655.35 m/s, outside [0, 100]
  wild.data[1] = 0xFF;
  decoder_.on_frame(wild);
  EgoState state = decoder_.state().load();
  const std::uint32_t speed_bit = 1U << static_cast<int>(EgoQuantity::speed);
  EXPECT_EQ(check_ego_state(state, 1020 * kMillisecond, 100 * kMillisecond).out_of_range, speed_bit);
  EXPECT_NEAR(value(state, EgoQuantity::speed), 12.5, 0.005) << "the wild value is not taken";
  EXPECT_EQ(state.received_ns[static_cast<std::size_t>(EgoQuantity::speed)], 1000 * kMillisecond);
  EXPECT_EQ(state.received_ns[static_cast<std::size_t>(EgoQuantity::yaw_rate)], 1010 * kMillisecond);

  decoder_.on_frame(frame("EgoMotion", {{"Speed", 13.0}}, 1020 * kMillisecond));
  state = decoder_.state().load();
  EXPECT_EQ(state.out_of_range, 0U) << "a good value clears the flag";
  EXPECT_NEAR(value(state, EgoQuantity::speed), 13.0, 0.005);

  CanFrame short_frame = frame("EgoSteering", {{"SteeringAngle", 0.1}}, 1030 * kMillisecond);
  short_frame.length = 1;  // the 16-bit signal is cut off
  decoder_.on_frame(short_frame);
  EXPECT_NE(decoder_.state().load().out_of_range & (1U << static_cast<int>(EgoQuantity::steering)), 0U);
}

TEST_F(EgoStateTest, IgnoresOtherIdsRemoteAndErrorFrames) {
  feed_all(1000 * kMillisecond);
  const std::uint64_t version = decoder_.state().version();
  CanFrame other = frame("EgoMotion", {{"Speed", 50.0}}, 2000 * kMillisecond);
  other.id = 0x7AB;
  decoder_.on_frame(other);
  CanFrame remote = frame("EgoMotion", {{"Speed", 50.0}}, 2000 * kMillisecond);
  remote.remote = true;
  decoder_.on_frame(remote);
  CanFrame error = remote;
  error.remote = false;
  error.error = true;
  decoder_.on_frame(error);
  EXPECT_EQ(decoder_.state().version(), version) << "nothing was published";
  EXPECT_NEAR(value(decoder_.state().load(), EgoQuantity::speed), 12.5, 0.005);
  const std::vector<CanIdFilter> filters = decoder_.filters();
  ASSERT_EQ(filters.size(), 3U);
  for (std::size_t i = 0; i < filters.size(); ++i) {
    EXPECT_EQ(filters[i].id, 256U + i);
    EXPECT_FALSE(filters[i].extended);
  }
}

TEST_F(EgoStateTest, DecodingAFrameAllocatesNothing) {
  const CanFrame motion = frame("EgoMotion", {{"Speed", 12.5}}, 1000 * kMillisecond);
  test::AllocationCounter counter;
  for (int i = 0; i < 1000; ++i) decoder_.on_frame(motion);
  EXPECT_EQ(counter.allocations_on_this_thread(), 0U);
}

TEST_F(EgoStateTest, ABadMappingIsRefusedNamingWhatIsMissing) {
  auto refusal = [this](std::vector<EgoSignalMapping> mapping) -> std::string {
    try {
      EgoStateDecoder decoder(database_, mapping);
    } catch (const DbcError& error) {
      return error.what();
    }
    return "(accepted)";
  };
  auto mapping = default_ego_mapping();
  mapping[0].message = "NoSuchMessage";
  EXPECT_NE(refusal(mapping).find("no message 'NoSuchMessage'"), std::string::npos);
  mapping = default_ego_mapping();
  mapping[1].signal = "NoSuchSignal";
  EXPECT_NE(refusal(mapping).find("has no signal 'NoSuchSignal'"), std::string::npos);
  mapping = default_ego_mapping();
  mapping.pop_back();
  EXPECT_NE(refusal(mapping).find("every quantity"), std::string::npos);
  mapping = default_ego_mapping();
  mapping[5].quantity = EgoQuantity::speed;
  EXPECT_NE(refusal(mapping).find("mapped twice"), std::string::npos);
}

TEST(EgoMapping, ConfigEntriesBecomeTheDefaultMappingForEgoDbc) {
  const std::vector<std::pair<std::string, std::string>> config = {{"speed", "EgoMotion.Speed"},
                                                                   {"accel", "EgoMotion.LongitudinalAcceleration"},
                                                                   {"yaw_rate", "EgoMotion.YawRate"},
                                                                   {"steering", "EgoSteering.SteeringAngle"},
                                                                   {"accel_command", "EgoCommand.AccelerationCommand"},
                                                                   {"steering_command", "EgoCommand.SteeringCommand"}};
  const std::vector<EgoSignalMapping> defaults = default_ego_mapping();
  ASSERT_EQ(defaults.size(), config.size());
  for (std::size_t i = 0; i < config.size(); ++i) {
    const EgoSignalMapping parsed = parse_ego_signal(config[i].first, config[i].second);
    EXPECT_EQ(parsed.quantity, defaults[i].quantity) << config[i].first;
    EXPECT_EQ(parsed.message, defaults[i].message);
    EXPECT_EQ(parsed.signal, defaults[i].signal);
    EXPECT_EQ(ego_quantity_name(parsed.quantity), config[i].first);
  }
}

TEST(EgoMapping, ABadEntryIsRefusedNamingIt) {
  auto refusal = [](std::string_view quantity, std::string_view value) -> std::string {
    try {
      (void)parse_ego_signal(quantity, value);
    } catch (const DbcError& error) {
      return error.what();
    }
    return "(accepted)";
  };
  EXPECT_NE(refusal("velocity", "EgoMotion.Speed").find("unknown quantity 'velocity'"), std::string::npos);
  for (const char* value : {"EgoMotionSpeed", ".Speed", "EgoMotion.", "Ego.Motion.Speed", ""}) {
    EXPECT_NE(refusal("speed", value).find("speed = '" + std::string(value) + "' is not"), std::string::npos) << value;
  }
}

// A vehicle's own DBC in its own units (tests/hal/dbc/vehicle_units.dbc):
// km/h, g, degrees per second (Latin-1 degree sign), a steering-wheel angle
// as magnitude and sign bit, commands in m/s2 and degrees.
class EgoUnitsTest : public ::testing::Test {
 protected:
  EgoUnitsTest() : database_(load_dbc(std::string(LSRE_TEST_DATA_DIR) + "/dbc/vehicle_units.dbc")) {}

  /// The mapping of this vehicle: steering through a 16:1 steering ratio.
  static std::vector<EgoSignalMapping> vehicle_mapping() {
    std::vector<EgoSignalMapping> mapping = {{EgoQuantity::speed, "WheelSpeeds", "VehicleSpeed"},
                                             {EgoQuantity::acceleration, "WheelSpeeds", "LongitudinalAccel"},
                                             {EgoQuantity::yaw_rate, "WheelSpeeds", "YawRate"},
                                             {EgoQuantity::steering, "SteeringWheel", "WheelAngle"},
                                             {EgoQuantity::acceleration_command, "Commands", "AccelRequest"},
                                             {EgoQuantity::steering_command, "Commands", "RoadWheelAngleRequest"}};
    mapping[3].sign_signal = "WheelAngleSign";
    mapping[3].scale = 1.0 / 16.0;
    return mapping;
  }

  CanFrame frame(const std::string& message_name, const std::vector<std::pair<std::string, double>>& values) {
    const DbcMessage& message = *database_.message(message_name);
    CanFrame result;
    result.id = message.id;
    result.length = static_cast<std::uint8_t>(message.length);
    result.timestamp_ns = 1000 * kMillisecond;
    for (const auto& [signal, value] : values) {
      EXPECT_TRUE(encode(*message.signal(signal), value, std::span<std::uint8_t>(result.data.data(), result.length)))
          << signal;
    }
    return result;
  }

  std::string refusal(const std::vector<EgoSignalMapping>& mapping) {
    try {
      EgoStateDecoder decoder(database_, mapping);
    } catch (const DbcError& error) {
      return error.what();
    }
    return "(accepted)";
  }

  DbcDatabase database_;
};

TEST_F(EgoUnitsTest, EachQuantityArrivesInTheModelsUnit) {
  EgoStateDecoder decoder(database_, vehicle_mapping());
  decoder.on_frame(frame("WheelSpeeds", {{"VehicleSpeed", 90.0}, {"LongitudinalAccel", -0.1}, {"YawRate", 10.0}}));
  decoder.on_frame(frame("SteeringWheel", {{"WheelAngle", 160.0}, {"WheelAngleSign", 1.0}}));
  decoder.on_frame(frame("Commands", {{"AccelRequest", 1.5}, {"RoadWheelAngleRequest", -9.0}}));
  const EgoState state = decoder.state().load();
  constexpr double kDegree = std::numbers::pi / 180.0;
  EXPECT_NEAR(value(state, EgoQuantity::speed), 25.0, 1e-9);  // 90 km/h
  EXPECT_NEAR(value(state, EgoQuantity::acceleration), -0.980665, 1e-9);
  EXPECT_NEAR(value(state, EgoQuantity::yaw_rate), 10.0 * kDegree, 1e-9);
  EXPECT_NEAR(value(state, EgoQuantity::steering), -10.0 * kDegree, 1e-9);  // 160 deg right at the wheel, 16:1
  EXPECT_NEAR(value(state, EgoQuantity::acceleration_command), 1.5, 1e-9);
  EXPECT_NEAR(value(state, EgoQuantity::steering_command), -9.0 * kDegree, 1e-9);
  EXPECT_EQ(state.out_of_range, 0U);

  decoder.on_frame(frame("SteeringWheel", {{"WheelAngle", 160.0}, {"WheelAngleSign", 0.0}}));
  EXPECT_NEAR(value(decoder.state().load(), EgoQuantity::steering), 10.0 * kDegree, 1e-9) << "sign 0: to the left";
}

TEST_F(EgoUnitsTest, TheConversionOfEachQuantityIsSaidForTheLog) {
  const EgoStateDecoder decoder(database_, vehicle_mapping());
  const std::vector<std::string>& lines = decoder.conversions();
  ASSERT_EQ(lines.size(), kEgoQuantityCount);
  EXPECT_EQ(lines[0], "speed = WheelSpeeds.VehicleSpeed in km/h, x 0.277778 to m/s");
  EXPECT_EQ(lines[3],
            "steering = SteeringWheel.WheelAngle in deg, negative when SteeringWheel.WheelAngleSign = 1, x 0.00109083 "
            "to rad");
}

TEST_F(EgoUnitsTest, TheSignSignalsNegativeValueIsConfigurable) {
  std::vector<EgoSignalMapping> mapping = vehicle_mapping();
  mapping[3].negative_when = 0.0;
  EgoStateDecoder decoder(database_, mapping);
  decoder.on_frame(frame("SteeringWheel", {{"WheelAngle", 32.0}, {"WheelAngleSign", 0.0}}));
  EXPECT_NEAR(value(decoder.state().load(), EgoQuantity::steering), -2.0 * std::numbers::pi / 180.0, 1e-9);
}

TEST_F(EgoUnitsTest, AMagnitudeOutOfItsRangeIsFlaggedNotConverted) {
  EgoStateDecoder decoder(database_, vehicle_mapping());
  decoder.on_frame(frame("SteeringWheel", {{"WheelAngle", 160.0}, {"WheelAngleSign", 0.0}}));
  CanFrame wild = frame("SteeringWheel", {});
  wild.data[0] = 0xFF;  // 15-bit magnitude 0x7FFF: 3276.7 deg, beyond the DBC's 780
  wild.data[1] = 0x7F;
  decoder.on_frame(wild);
  const EgoState state = decoder.state().load();
  EXPECT_EQ(state.out_of_range, 1U << static_cast<unsigned>(EgoQuantity::steering));
  EXPECT_NEAR(value(state, EgoQuantity::steering), 10.0 * std::numbers::pi / 180.0, 1e-9) << "the last good value";
}

TEST_F(EgoUnitsTest, AUnitThatIsMissingUnknownOrOfAnotherQuantityIsRefusedByName) {
  std::vector<EgoSignalMapping> mapping = vehicle_mapping();
  mapping[0].message = "Commands";
  mapping[0].signal = "Unitless";
  EXPECT_EQ(refusal(mapping),
            "ego mapping: speed = Commands.Unitless: the DBC gives the signal no unit; state it in the mapping "
            "(unit = ...): speed is a speed (m/s, km/h, mph, kn)");
  mapping[0].unit = "km/h";
  EXPECT_EQ(refusal(mapping), "(accepted)") << "a unit stated in the mapping stands in for the DBC's";
  mapping[0].unit = "furlong/fortnight";
  EXPECT_EQ(refusal(mapping),
            "ego mapping: speed = Commands.Unitless: the unit 'furlong/fortnight' is not a unit lsre knows; speed is a "
            "speed (m/s, km/h, mph, kn)");

  mapping = vehicle_mapping();
  mapping[0].message = "Commands";
  mapping[0].signal = "Distance";
  EXPECT_EQ(refusal(mapping),
            "ego mapping: speed = Commands.Distance: the DBC's unit 'm' is not a unit lsre knows; speed is a speed "
            "(m/s, km/h, mph, kn)");

  mapping = vehicle_mapping();
  mapping[2].signal = "VehicleSpeed";
  EXPECT_EQ(refusal(mapping),
            "ego mapping: yaw_rate = WheelSpeeds.VehicleSpeed: the DBC's unit 'km/h' is a speed; yaw_rate is an "
            "angular rate (rad/s, deg/s)");
}

TEST_F(EgoUnitsTest, ASteeringWheelAngleIsRefusedUnlessItsRatioIsStated) {
  std::vector<EgoSignalMapping> mapping = vehicle_mapping();
  mapping[3].signal = "SignedWheelAngle";
  mapping[3].sign_signal.clear();
  mapping[3].scale.reset();
  EXPECT_EQ(refusal(mapping),
            "ego mapping: steering = SteeringWheel.SignedWheelAngle: its DBC range reaches 13.6136 rad, more than a "
            "road wheel turns (pi/2): a steering-wheel angle? State scale = 1 / the steering ratio (scale = 1 if it "
            "is a road-wheel angle)");
  mapping[3].scale = 1.0 / 16.0;
  EXPECT_EQ(refusal(mapping), "(accepted)");
  mapping[5].message = "SteeringWheel";
  mapping[5].signal = "SignedWheelAngle";
  EXPECT_NE(refusal(mapping).find("steering_command = SteeringWheel.SignedWheelAngle: its DBC range reaches"),
            std::string::npos)
      << "the command is a road-wheel angle too";
}

TEST_F(EgoUnitsTest, ASignSignalMustExistBeInTheMessageAndGoWithAnUnsignedMagnitude) {
  std::vector<EgoSignalMapping> mapping = vehicle_mapping();
  mapping[3].sign_signal = "NoSuchSign";
  EXPECT_EQ(refusal(mapping),
            "ego mapping: steering = SteeringWheel.WheelAngle: message 'SteeringWheel' has no sign signal "
            "'NoSuchSign'");
  mapping = vehicle_mapping();
  mapping[3].signal = "SignedWheelAngle";
  EXPECT_EQ(refusal(mapping),
            "ego mapping: steering = SteeringWheel.SignedWheelAngle: the signal is signed itself; a sign signal goes "
            "with an unsigned magnitude");

  const EgoSignalMapping steering = vehicle_mapping()[3];
  EXPECT_EQ(parse_sign_signal(steering, "SteeringWheel.WheelAngleSign"), "WheelAngleSign");
  auto sign_refusal = [&](std::string_view text) -> std::string {
    try {
      (void)parse_sign_signal(steering, text);
    } catch (const DbcError& error) {
      return error.what();
    }
    return "(accepted)";
  };
  EXPECT_EQ(sign_refusal("Commands.Sign"),
            "ego mapping: steering = SteeringWheel.WheelAngle: sign 'Commands.Sign' is in message 'Commands'; a sign "
            "must be in the magnitude's message ('SteeringWheel')");
  EXPECT_EQ(sign_refusal("WheelAngleSign"),
            "ego mapping: steering = SteeringWheel.WheelAngle: sign 'WheelAngleSign' is not \"Message.Signal\"");
}

TEST_F(EgoUnitsTest, DecodingWithUnitsAndASignAllocatesNothing) {
  EgoStateDecoder decoder(database_, vehicle_mapping());
  const CanFrame steering = frame("SteeringWheel", {{"WheelAngle", 160.0}, {"WheelAngleSign", 1.0}});
  const CanFrame speeds = frame("WheelSpeeds", {{"VehicleSpeed", 90.0}});
  test::AllocationCounter counter;
  for (int i = 0; i < 1000; ++i) {
    decoder.on_frame(steering);
    decoder.on_frame(speeds);
  }
  EXPECT_EQ(counter.allocations_on_this_thread(), 0U);
}

}  // namespace
}  // namespace lsre::hal
