// lsred.toml: the shipped file parses to what it documents, and every kind of
// mistake (unknown key, wrong type, out of range, inconsistent values, bad
// TOML) stops with the file, line, column and key.
#include "lsre/daemon/daemon_config.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "lsre/config/config_error.hpp"

namespace lsre::daemon {
namespace {

constexpr const char* kMinimal = R"(
[model]
path = "model.safetensors"
[cameras.front]
source = "replay:clip/cam/front"
width = 64
height = 64
[can]
dbc = "ego.dbc"
)";

std::string refusal(const std::string& text) {
  try {
    (void)parse_daemon_config(text, "test.toml");
  } catch (const config::ConfigError& error) {
    return error.what();
  }
  return "(accepted)";
}

TEST(DaemonConfig, TheShippedConfigParsesToItsDocumentedDefaults) {
  const DaemonConfig config = load_daemon_config(LSRE_CONFIG_DIR "/lsred.toml");
  EXPECT_EQ(config.model.path, "/var/lib/lsre/model.safetensors");
  EXPECT_EQ(config.model.engine, "auto");
  ASSERT_EQ(config.cameras.size(), 4U);
  EXPECT_EQ(config.cameras[0].view, "front");
  EXPECT_EQ(config.cameras[3].view, "rear");
  EXPECT_EQ(config.cameras[2].source, "/dev/video2");
  EXPECT_EQ(config.cameras[1].width, 640);
  EXPECT_EQ(config.camera_health.stale_after_ns, 250'000'000);
  EXPECT_EQ(config.can.interface, "can0");
  EXPECT_EQ(config.can.timeout_ns, 200'000'000);
  ASSERT_EQ(config.can.ego.size(), 6U);
  EXPECT_EQ(config.can.ego[2].signal, "YawRate");
  EXPECT_EQ(config.can_output.id, 0x3A0U);
  EXPECT_EQ(config.can_output.data_id, 0x1A0);
  EXPECT_EQ(config.can_output.send_timeout_ns, 2'000'000);
  EXPECT_EQ(config.tick.period_ns, 100'000'000);
  EXPECT_EQ(config.tick.budget_ns, 20'000'000);
  EXPECT_EQ(config.realtime.tick_priority, 50);
  EXPECT_FALSE(config.hysteresis.state_theta_low.has_value());
  EXPECT_FALSE(config.hysteresis.warning_theta_high.has_value());
  EXPECT_FALSE(config.hysteresis.state_window.has_value());
  EXPECT_EQ(config.dds.risk_topic, "rt/lsre/semantic_risk");
  EXPECT_EQ(config.watchdog.stall_after_ns, 300'000'000);
  EXPECT_EQ(config.logging.level, "info");
}

TEST(DaemonConfig, RelativePathsAreRelativeToTheConfigFile) {
  const std::string path = testing::TempDir() + "/lsre_relative.toml";
  {
    std::FILE* file = std::fopen(path.c_str(), "w");
    std::fputs(kMinimal, file);
    std::fputs("interface = \"replay:clip/can.log\"\n", file);
    std::fclose(file);
  }
  const DaemonConfig config = load_daemon_config(path);
  const std::string folder = std::filesystem::path(path).parent_path().string();
  EXPECT_EQ(config.model.path, folder + "/model.safetensors");
  EXPECT_EQ(config.cameras[0].source, "replay:" + folder + "/clip/cam/front");
  EXPECT_EQ(config.can.dbc, folder + "/ego.dbc");
  EXPECT_EQ(config.can.interface, "replay:" + folder + "/clip/can.log");
  EXPECT_EQ(config.can.ego.size(), 6U) << "no [can.ego]: config/ego.dbc's mapping";
  std::remove(path.c_str());
}

// A Cyclone DDS config given as a file name is the file next to lsred.toml, as a
// file:// URL; a URL or inline XML is passed on unchanged.
TEST(DaemonConfig, ACycloneDdsFileNameIsRelativeToTheConfigFile) {
  const std::string path = testing::TempDir() + "/lsre_dds_relative.toml";
  const auto load_with = [&](const std::string& value) {
    std::FILE* file = std::fopen(path.c_str(), "w");
    std::fputs(kMinimal, file);
    std::fputs(("[dds]\ncyclonedds_config = '" + value + "'\n").c_str(), file);
    std::fclose(file);
    return load_daemon_config(path).dds.cyclonedds_config;
  };
  const std::string folder =
      std::filesystem::absolute(std::filesystem::path(path).parent_path()).lexically_normal().string();
  EXPECT_EQ(load_with("cyclonedds.xml"), "file://" + folder + "/cyclonedds.xml");
  EXPECT_EQ(load_with("file:///etc/lsre/cyclonedds.xml"), "file:///etc/lsre/cyclonedds.xml");
  EXPECT_EQ(load_with("<CycloneDDS/>"), "<CycloneDDS/>");
  std::remove(path.c_str());
}

TEST(DaemonConfig, AnEgoEntryMayStateItsUnitScaleAndSign) {
  const DaemonConfig config = parse_daemon_config(std::string(kMinimal) + R"(
[can.ego]
speed = "WheelSpeeds.VehicleSpeed"
accel = "WheelSpeeds.LongitudinalAccel"
yaw_rate = "WheelSpeeds.YawRate"
accel_command = "Commands.AccelRequest"
steering_command = "Commands.RoadWheelAngleRequest"
[can.ego.steering]
signal = "SteeringWheel.WheelAngle"
unit = "deg"
scale = 0.0625
sign = "SteeringWheel.WheelAngleSign"
negative_when = 0
)",
                                                  "test.toml");
  ASSERT_EQ(config.can.ego.size(), 6U);
  EXPECT_EQ(config.can.ego[0].signal, "VehicleSpeed");
  EXPECT_TRUE(config.can.ego[0].unit.empty()) << "a plain entry takes the DBC's unit";
  EXPECT_FALSE(config.can.ego[0].scale.has_value());
  EXPECT_TRUE(config.can.ego[0].sign_signal.empty());
  const hal::EgoSignalMapping& steering = config.can.ego[5];
  EXPECT_EQ(steering.quantity, hal::EgoQuantity::steering);
  EXPECT_EQ(steering.message, "SteeringWheel");
  EXPECT_EQ(steering.signal, "WheelAngle");
  EXPECT_EQ(steering.unit, "deg");
  EXPECT_EQ(steering.scale, 0.0625);
  EXPECT_EQ(steering.sign_signal, "WheelAngleSign");
  EXPECT_EQ(steering.negative_when, 0.0);
}

TEST(DaemonConfig, TextOutsideAsciiMayStandInStringsAndComments) {
  const std::string text = std::string(kMinimal) +
                           "# Fahrzeug \xC3\xBC\n[recorder]\nspool = \"/var/\xC3\xBC\" # \xC2\xA1\n"
                           "[dds]\nrisk_topic = '''rt/\xC3\xBC'''\n";
  const DaemonConfig config = parse_daemon_config(text, "test.toml");
  EXPECT_EQ(config.recorder.spool, "/var/\xC3\xBC");
  EXPECT_EQ(config.dds.risk_topic, "rt/\xC3\xBC");
}

TEST(DaemonConfig, AFileTooLargeForAConfigIsRefusedBeforeItIsRead) {
  const std::string path = std::filesystem::temp_directory_path() / "lsre_config_test_huge.toml";
  std::ofstream(path, std::ios::trunc).close();
  std::filesystem::resize_file(path, std::uintmax_t{2} << 30);  // 2 GiB, sparse: nothing is written
  std::string message = "(accepted)";
  try {
    (void)load_daemon_config(path);
  } catch (const config::ConfigError& error) {
    message = error.what();
  }
  std::filesystem::remove(path);
  EXPECT_EQ(message, path + ": 2147483648 bytes; a config file is at most 1048576 bytes");
}

TEST(DaemonConfig, EveryMistakeNamesItsPlaceAndWhatWasExpected) {
  struct Case {
    std::string text;
    std::string expected;
  };
  const std::string base = kMinimal;
  const Case cases[] = {
      {base + "[tick]\nperiod_ms = 100\nbudjet_ms = 5\n", "test.toml:12:13: tick.budjet_ms: unknown key"},
      {base + "[tick]\nbudget_ms = \"5\"\n", "tick.budget_ms: expected an integer, got a string"},
      {base + "[tick]\nbudget_ms = 250\n", "tick.budget_ms: must not exceed tick.period_ms (100)"},
      {base + "[tick]\nperiod_ms = 0\n", "tick.period_ms: must be in 10..10000, got 0"},
      {base + "[model.extra]\n", "model.extra: unknown key"},
      {base + "[cameras.top]\nsource = \"0\"\n", "cameras.top: unknown key (expected a view"},
      {base + "[cameras.rear]\nsource = \"0\"\nwidth = 64\n", "cameras.rear.height: is required"},
      {base + "[can.ego]\nvelocity = \"EgoMotion.Speed\"\n", "can.ego.velocity: ego mapping: unknown quantity"},
      {base + "[can.ego]\nspeed = \"EgoMotionSpeed\"\n", "can.ego.speed: ego mapping: speed = 'EgoMotionSpeed'"},
      {base + "[can.ego.steering]\nunit = \"deg\"\n", "can.ego.steering.signal: is required (a string)"},
      {base + "[can.ego.steering]\nsignal = \"Wheel.Angle\"\nratio = 16\n", "can.ego.steering.ratio: unknown key"},
      {base + "[can.ego.steering]\nsignal = \"Wheel.Angle\"\nscale = 0\n", "can.ego.steering.scale: must not be 0"},
      {base + "[can.ego.steering]\nsignal = \"Wheel.Angle\"\nsign = \"Other.Sign\"\n",
       "can.ego.steering.sign: ego mapping: steering = Wheel.Angle: sign 'Other.Sign' is in message 'Other'"},
      {base + "[can.ego.steering]\nsignal = \"Wheel.Angle\"\nnegative_when = 0\n",
       "can.ego.steering.negative_when: needs a sign signal"},
      {base + "[can.ego.steering]\nsignal = \"WheelAngle\"\n",
       "can.ego.steering.signal: ego mapping: steering = 'WheelAngle' is not \"Message.Signal\""},
      {base + "[recorder]\nspool = \"/var/spool/lsre\\u0000/etc\"\n", "recorder.spool: contains a NUL character"},
      {base + "[tick]\nperiod_ms\xC2\xA0= 100\n",
       "test.toml:11:10: a character outside ASCII outside a string or comment"},
      {base + "[tick]\n\xC2\xA1period_ms = 100\n", "test.toml:11:1: a character outside ASCII"},
      {base + "[dds]\nrisk_topic = \"\"\"a\\\nb\"\"\"\nx\xC2\xA0= 1\n", "test.toml:13:2: a character outside ASCII"},
      {base + "[dds]\ndomain = 300\n", "dds.domain: must be in 0..232, got 300"},
      {base + "[hysteresis]\nstate_theta_low = 0.5\nstate_theta_high = 0.1\n",
       "hysteresis.state_theta_low: must be below hysteresis.state_theta_high"},
      {base + "[hysteresis]\nwarning_theta_low = 0.1\nwarning_theta_high = 0.1\n",
       "hysteresis.warning_theta_low: must be below hysteresis.warning_theta_high"},
      {base + "[hysteresis]\nstate_window = 17\n", "hysteresis.state_window"},
      {base + "[hysteresis]\nsignal = \"value\"\n", "hysteresis.signal"},
      {base + "[watchdog]\nstall_after_ms = 50\n", "watchdog.stall_after_ms: must exceed tick.period_ms"},
      {base + "[logging]\nlevel = \"verbose\"\n", "logging.level: expected one of"},
      {base + "[realtime]\nlock_memory = 1\n", "realtime.lock_memory: expected true or false, got an integer"},
      {base + "[can_output]\nid = 0x20000000\n", "can_output.id: must be in 0..536870911"},
      {base + "[model]\n", "test.toml:10:1: Error while parsing table header: cannot redefine existing table 'model'"},
      {base + "wat\n", "test.toml:10:4: Error while parsing key-value pair"},
      {"[can]\ndbc = \"x\"\n[cameras.front]\nsource = \"0\"\nwidth = 1\nheight = 1\n", "model.path: is required"},
      {"[model]\npath = \"m\"\n[can]\ndbc = \"x\"\n", "cameras: no camera configured"},
      {"[model]\npath = \"m\"\nsha256 = \"abc\"\n", "test.toml:3:10: model.sha256: expected 64 hex digits"},
      {"[model]\npath = \"m\"\nengine = \"gpu\"\n", "model.engine: expected one of \"auto\", \"cpu\", \"cuda\""},
  };
  for (const Case& item : cases) {
    const std::string message = refusal(item.text);
    EXPECT_NE(message.find(item.expected), std::string::npos) << "expected '" << item.expected << "' in: " << message;
  }
}

}  // namespace
}  // namespace lsre::daemon
