// Ego state from CAN with config/ego.dbc: frames encoded by the DBC codec
// decode back into the state, stale and out-of-range quantities are flagged
// (never guessed), other frames are ignored, a bad mapping is refused, and
// decoding a frame allocates nothing.
#include "lsre/hal/ego_state.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace lsre::hal
