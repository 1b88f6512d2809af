// lsred as a process, watched from this one as a DDS subscriber would watch
// it (Cyclone DDS on loopback, each test its own domain): reports every
// period, SIGSTOP seen as a missed deadline and lost liveliness, a stalled
// tick seen by the watchdog and published as FAULT, a stalled camera and a tick over
// budget, a clean SIGTERM with a final report, and start-up refusals.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "lsre/daemon/dds_link.hpp"
#include "lsre/daemon/fault_flags.hpp"
#include "lsre/hal/camera_health.hpp"
#include "test_clip.hpp"

extern char** environ;

namespace lsre::daemon {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

/// lsred started with posix_spawn; stderr goes to a file the test can read.
class LsredProcess {
 public:
  LsredProcess(const std::vector<std::string>& arguments, const std::string& log_path,
               const std::vector<std::string>& extra_environment = {})
      : log_path_(log_path) {
    std::vector<std::string> all = {LSRE_LSRED};
    all.insert(all.end(), arguments.begin(), arguments.end());
    std::vector<char*> argv;
    for (std::string& argument : all) argv.push_back(argument.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    std::vector<std::string> environment = extra_environment;
    for (char** variable = environ; *variable != nullptr; ++variable) environment.emplace_back(*variable);
    std::vector<char*> envp;
    for (std::string& variable : environment) envp.push_back(variable.data());
    envp.push_back(nullptr);
    EXPECT_EQ(posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), envp.data()), 0);
    posix_spawn_file_actions_destroy(&actions);
  }
  ~LsredProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  void signal(int number) const { kill(pid_, number); }
  /// The exit code, or -1 when it has not exited within `timeout`.
  int wait_for_exit(std::chrono::milliseconds timeout) {
    const auto give_up = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < give_up) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(milliseconds(10));
    }
    return -1;
  }
  [[nodiscard]] std::string log() const {
    std::ifstream file(log_path_);
    std::stringstream text;
    text << file.rdbuf();
    return text.str();
  }

 private:
  pid_t pid_ = 0;
  bool exited_ = false;
  std::string log_path_;
};

class LsredProcessTest : public ::testing::Test {
 protected:
  /// A clip, a model and a config replaying them in real time on a domain of this test's own.
  void prepare(const test::TestClipOptions& clip, const std::string& extra = "") {
    folder_ = test::fresh_test_folder(::testing::UnitTest::GetInstance()->current_test_info()->name());
    test::write_test_clip(folder_ + "/clip", clip);
    test::write_test_model(folder_ + "/model.safetensors");
    settings_.domain = test::test_dds_domain(100, 130);
    settings_.cyclonedds_config = "file://" LSRE_CONFIG_DIR "/cyclonedds.xml";
    test::write_test_config(folder_ + "/lsred.toml", folder_ + "/clip", folder_ + "/model.safetensors", extra,
                            settings_.domain);
  }
  void TearDown() override { std::filesystem::remove_all(folder_); }

  std::unique_ptr<LsredProcess> start(std::vector<std::string> extra_arguments = {},
                                      const std::vector<std::string>& environment = {}) {
    std::vector<std::string> arguments = {"--config", folder_ + "/lsred.toml"};
    arguments.insert(arguments.end(), extra_arguments.begin(), extra_arguments.end());
    return std::make_unique<LsredProcess>(arguments, folder_ + "/lsred.log", environment);
  }

  /// Reports until `predicate` holds for one, or `timeout`; returns that report.
  template <typename Predicate>
  std::optional<TickReport> wait_for(DdsSubscriber& subscriber, Predicate predicate, std::chrono::seconds timeout) {
    const auto give_up = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < give_up) {
      const std::optional<TickReport> report = subscriber.next_report(milliseconds(200));
      if (report && predicate(*report)) return report;
    }
    return std::nullopt;
  }

  std::string folder_;
  DdsSettings settings_;
};

TEST_F(LsredProcessTest, PublishesEveryPeriodAndStopsCleanlyOnSigtermWithAFinalReport) {
  prepare({.frames = 100});
  DdsSubscriber subscriber(settings_);
  auto lsred = start();
  std::vector<TickReport> reports;
  const auto give_up = std::chrono::steady_clock::now() + seconds(20);
  while (reports.size() < 15 && std::chrono::steady_clock::now() < give_up) {
    const std::optional<TickReport> report = subscriber.next_report(milliseconds(500));
    if (report && (report->faults & kFaultNotRunning) == 0) reports.push_back(*report);
  }
  ASSERT_EQ(reports.size(), 15U) << lsred->log();
  std::size_t assessed = 0;
  for (std::size_t i = 1; i < reports.size(); ++i) {
    EXPECT_GT(reports[i].tick, reports[i - 1].tick);
    EXPECT_GT(reports[i].stamp_ns, reports[i - 1].stamp_ns);
    if (reports[i].state != models::RiskState::fault) ++assessed;
  }
  // One report per 100 ms period: the mean over the run, which one late tick
  // on a busy machine moves by its lateness / 14 (a single gap would by all of it).
  const double mean_period_ms = static_cast<double>(reports.back().stamp_ns - reports.front().stamp_ns) / 1e6 /
                                static_cast<double>(reports.back().tick - reports.front().tick);
  EXPECT_NEAR(mean_period_ms, 100.0, 20.0);
  EXPECT_GE(assessed, 12U) << "the replayed inputs are sound: the model assesses them";
  const std::optional<HealthReport> health = subscriber.next_health(seconds(3));
  ASSERT_TRUE(health.has_value());
  EXPECT_NE(health->model_id.find("lsre-v1 sha256:"), std::string::npos);
  EXPECT_EQ(health->engine, "cpu");
  EXPECT_GT(health->ticks, 0U);
  EXPECT_NE(lsred->log().find("cpu engine: "), std::string::npos) << "start-up says how the engine's memory is backed";

  const auto stop_sent = std::chrono::steady_clock::now();
  lsred->signal(SIGTERM);
  EXPECT_EQ(lsred->wait_for_exit(seconds(5)), 0) << lsred->log();
  EXPECT_LT(std::chrono::steady_clock::now() - stop_sent, milliseconds(1000)) << "stops within a period or so";
  const std::optional<TickReport> last = wait_for(
      subscriber, [](const TickReport& r) { return (r.faults & kFaultNotRunning) != 0; }, seconds(3));
  ASSERT_TRUE(last.has_value()) << "a final report";
  EXPECT_EQ(last->state, models::RiskState::fault);
}

TEST_F(LsredProcessTest, LsreMonitorOncePrintsAReportAsJson) {
  prepare({.frames = 100});
  auto lsred = start();
  const std::string command = std::string(LSRE_LSRE) + " monitor --once --timeout 15 --domain " +
                              std::to_string(settings_.domain) + " --cyclonedds-config " + settings_.cyclonedds_config;
  std::FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char line[1024] = {};
  const bool got_line = std::fgets(line, sizeof(line), pipe) != nullptr;
  const int status = pclose(pipe);
  ASSERT_TRUE(got_line) << lsred->log();
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const std::string json = line;
  EXPECT_EQ(json.rfind("{\"tick\": ", 0), 0U) << json;
  EXPECT_NE(json.find("\"state\": \""), std::string::npos) << json;
  EXPECT_NE(json.find("\"deadline_misses\": "), std::string::npos) << json;
  lsred->signal(SIGTERM);
  EXPECT_EQ(lsred->wait_for_exit(seconds(5)), 0);
}

TEST_F(LsredProcessTest, SigstopIsSeenAsAMissedDeadlineAndLostLiveliness) {
  prepare({.frames = 100});
  DdsSubscriber subscriber(settings_);
  auto lsred = start();
  ASSERT_TRUE(wait_for(
      subscriber, [](const TickReport& r) { return r.tick >= 3; }, seconds(20)))
      << lsred->log();
  const std::uint32_t missed_before = subscriber.risk_status().deadline_missed_total;
  lsred->signal(SIGSTOP);
  bool missed = false;
  bool lost = false;
  for (int i = 0; i < 300 && !(missed && lost); ++i) {
    std::this_thread::sleep_for(milliseconds(10));
    const DdsReaderStatus status = subscriber.risk_status();
    missed = missed || status.deadline_missed_total > missed_before;
    lost = lost || status.not_alive_writers > 0;
  }
  lsred->signal(SIGCONT);
  EXPECT_TRUE(missed) << "requested deadline (150 ms) missed";
  EXPECT_TRUE(lost) << "liveliness (300 ms lease) lost";
  EXPECT_TRUE(wait_for(
      subscriber, [](const TickReport&) { return true; }, seconds(5)))
      << "reports resume";
  lsred->signal(SIGTERM);
  EXPECT_EQ(lsred->wait_for_exit(seconds(5)), 0) << lsred->log();
}

TEST_F(LsredProcessTest, AStalledTickIsPublishedAsFaultByTheWatchdog) {
  prepare({.frames = 100});
  DdsSubscriber subscriber(settings_);
  auto lsred = start({"--inject-tick-stall-at", "5"});
  const std::optional<TickReport> stalled = wait_for(
      subscriber, [](const TickReport& r) { return (r.faults & kFaultTickStalled) != 0; }, seconds(20));
  ASSERT_TRUE(stalled.has_value()) << lsred->log();
  EXPECT_EQ(stalled->state, models::RiskState::fault);
  EXPECT_TRUE(wait_for(
      subscriber, [](const TickReport& r) { return r.tick > 6 && (r.faults & kFaultTickStalled) == 0; }, seconds(10)))
      << "the tick comes back";
  lsred->signal(SIGTERM);
  EXPECT_EQ(lsred->wait_for_exit(seconds(5)), 0);
  EXPECT_NE(lsred->log().find("watchdog: the tick thread has stalled"), std::string::npos) << lsred->log();
}

/// systemd's side of sd_notify: a datagram socket that collects what lsred says, with arrival times.
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path) : path_(path) {
    socket_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::snprintf(address.sun_path, sizeof(address.sun_path), "%s", path.c_str());
    EXPECT_EQ(bind(socket_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)), 0) << path;
    timeval timeout{0, 50'000};
    setsockopt(socket_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  }
  ~NotifySocket() {
    close(socket_);
    unlink(path_.c_str());
  }
  struct Message {
    std::string text;
    std::chrono::steady_clock::time_point at;
  };
  /// Everything received during `duration`.
  std::vector<Message> collect(std::chrono::milliseconds duration) {
    std::vector<Message> messages;
    const auto end = std::chrono::steady_clock::now() + duration;
    char buffer[512];
    while (std::chrono::steady_clock::now() < end) {
      const ssize_t size = recv(socket_, buffer, sizeof(buffer), 0);
      if (size > 0)
        messages.push_back({std::string(buffer, static_cast<std::size_t>(size)), std::chrono::steady_clock::now()});
    }
    return messages;
  }

 private:
  std::string path_;
  int socket_ = -1;
};

TEST_F(LsredProcessTest, TellsSystemdReadyAndStopsItsWatchdogPingsWhileTheTickStalls) {
  prepare({.frames = 100});
  {  // this test wants the systemd watchdog on
    std::ifstream in(folder_ + "/lsred.toml");
    std::stringstream text;
    text << in.rdbuf();
    std::string config = text.str();
    config.replace(config.find("systemd = false"), 15, "systemd = true");
    std::ofstream(folder_ + "/lsred.toml") << config;
  }
  NotifySocket notify(folder_ + "/notify.sock");
  // WATCHDOG_USEC=300000: lsred pings every 100 ms. Tick 15 stalls for 600 ms.
  auto lsred =
      start({"--inject-tick-stall-at", "15"}, {"NOTIFY_SOCKET=" + folder_ + "/notify.sock", "WATCHDOG_USEC=300000"});
  const std::vector<NotifySocket::Message> messages = notify.collect(milliseconds(4500));
  lsred->signal(SIGTERM);
  const std::vector<NotifySocket::Message> stopping = notify.collect(milliseconds(500));
  EXPECT_EQ(lsred->wait_for_exit(seconds(5)), 0) << lsred->log();

  ASSERT_FALSE(messages.empty()) << lsred->log();
  EXPECT_NE(messages.front().text.find("READY=1"), std::string::npos) << messages.front().text;
  std::vector<std::chrono::steady_clock::time_point> pings;
  for (const auto& message : messages) {
    if (message.text == "WATCHDOG=1") pings.push_back(message.at);
  }
  ASSERT_GE(pings.size(), 10U) << "about ten pings a second while healthy";
  auto longest_gap = std::chrono::steady_clock::duration::zero();
  std::size_t gap_end = 0;
  for (std::size_t i = 1; i < pings.size(); ++i) {
    if (pings[i] - pings[i - 1] > longest_gap) {
      longest_gap = pings[i] - pings[i - 1];
      gap_end = i;
    }
  }
  // Healthy pings are 100 ms apart; the stall (600 ms, detected after 300 ms) leaves a gap of at least 310 ms.
  EXPECT_GT(longest_gap, milliseconds(250)) << "no pings while the tick is stalled: systemd would restart lsred";
  EXPECT_LT(gap_end + 3, pings.size()) << "pings resume once the tick is back";
  const bool said_stopping = std::any_of(stopping.begin(), stopping.end(), [](const NotifySocket::Message& m) {
    return m.text.find("STOPPING=1") != std::string::npos;
  });
  EXPECT_TRUE(said_stopping);
}

TEST_F(LsredProcessTest, ACameraThatStopsIsAStaleFault) {
  prepare({.frames = 100, .front_frames = 10});
  DdsSubscriber subscriber(settings_);
  auto lsred = start();
  const std::optional<TickReport> stale = wait_for(
      subscriber, [](const TickReport& r) { return (r.faults & kFaultCameraStale) != 0; }, seconds(20));
  ASSERT_TRUE(stale.has_value()) << lsred->log();
  EXPECT_EQ(stale->state, models::RiskState::fault);
  EXPECT_EQ(stale->faults & (kFaultCameraFront | kFaultCameraLeft | kFaultCameraRight | kFaultCameraRear),
            kFaultCameraFront);
  // The health topic says which camera and how old its newest frame is.
  std::optional<HealthReport> health;
  for (int i = 0; i < 5 && !(health && health->camera_faults[0] != 0); ++i) health = subscriber.next_health(seconds(2));
  ASSERT_TRUE(health.has_value());
  EXPECT_EQ(health->camera_faults[0] & hal::kCameraStale, hal::kCameraStale);
  EXPECT_GT(health->camera_age_ms[0], 250.0F);
  EXPECT_EQ(health->camera_faults[1], 0U);
  lsred->signal(SIGTERM);
  EXPECT_EQ(lsred->wait_for_exit(seconds(5)), 0);
}

TEST_F(LsredProcessTest, ATickOverItsBudgetCutsTheRolloutShortAndSaysSo) {
  prepare({.frames = 100}, "[tick]\nbudget_ms = 1\n");
  DdsSubscriber subscriber(settings_);
  auto lsred = start();
  const std::optional<TickReport> cut = wait_for(
      subscriber, [](const TickReport& r) { return r.state != models::RiskState::fault && r.rollout_cut_short; },
      seconds(20));
  ASSERT_TRUE(cut.has_value()) << lsred->log();
  EXPECT_LT(cut->rollout_steps, 50);
  lsred->signal(SIGTERM);
  EXPECT_EQ(lsred->wait_for_exit(seconds(5)), 0);
}

TEST_F(LsredProcessTest, StartUpRefusalsExitNonZeroNamingTheProblem) {
  prepare({.frames = 2});
  {
    auto check = start({"--check-config", "--no-dds"});
    EXPECT_EQ(check->wait_for_exit(seconds(20)), 0) << check->log();
  }
  {
    // A camera whose lens is not the one the model was trained for (90 degrees).
    std::stringstream text;
    text << std::ifstream(folder_ + "/lsred.toml").rdbuf();
    std::string config = text.str();
    const std::string front = "[cameras.front]\n";
    const std::string original = config;
    config.insert(config.find(front) + front.size(), "horizontal_fov_deg = 60\n");
    std::ofstream(folder_ + "/lsred.toml", std::ios::trunc) << config;
    auto other_lens = start({"--check-config", "--no-dds"});
    EXPECT_EQ(other_lens->wait_for_exit(seconds(20)), 2);
    EXPECT_NE(other_lens->log().find("cameras.front.horizontal_fov_deg: 60.000000 degrees, but the model"),
              std::string::npos)
        << other_lens->log();
    std::ofstream(folder_ + "/lsred.toml", std::ios::trunc) << original;
  }
  {
    // A replayed CAN log of garbage only: every tick would be FAULT.
    const std::string log = folder_ + "/clip/can.log";
    std::filesystem::copy_file(log, log + ".kept");
    std::ofstream(log, std::ios::trunc) << "not a frame\n(1.0) can0 123#112\n";
    auto garbage = start({"--check-config", "--no-dds"});
    EXPECT_EQ(garbage->wait_for_exit(seconds(20)), 2);
    EXPECT_NE(garbage->log().find("can.interface: " + log +
                                  " has no CAN frame (2 line(s), none a CAN frame; line 1: timestamp 'not' is not"),
              std::string::npos)
        << garbage->log();
    std::ofstream(log, std::ios::trunc).close();
    auto empty = start({"--check-config", "--no-dds"});
    EXPECT_EQ(empty->wait_for_exit(seconds(20)), 2);
    EXPECT_NE(empty->log().find("has no CAN frame (the log is empty)"), std::string::npos) << empty->log();
    std::filesystem::rename(log + ".kept", log);
  }
  std::ofstream(folder_ + "/model.safetensors", std::ios::trunc) << "not a model";
  {
    auto corrupt = start({"--no-dds"});
    EXPECT_EQ(corrupt->wait_for_exit(seconds(20)), 1);
    EXPECT_NE(corrupt->log().find(folder_ + "/model.safetensors"), std::string::npos) << corrupt->log();
  }
  std::ofstream(folder_ + "/lsred.toml", std::ios::app) << "[tick]\nperiod_ms = 5\n";
  {
    auto bad = start({"--check-config"});
    EXPECT_EQ(bad->wait_for_exit(seconds(20)), 2);
    EXPECT_NE(bad->log().find("tick.period_ms: must be in 10..10000, got 5"), std::string::npos) << bad->log();
  }
}

TEST_F(LsredProcessTest, CheckConfigSaysHowEachEgoSignalIsConvertedAndRefusesASteeringWheelAngle) {
  prepare({.frames = 2});
  std::stringstream text;
  text << std::ifstream(folder_ + "/lsred.toml").rdbuf();
  std::string config = text.str();
  const std::string ego_dbc = LSRE_CONFIG_DIR "/ego.dbc";
  config.replace(config.find(ego_dbc), ego_dbc.size(), LSRE_TEST_DBC_DIR "/vehicle_units.dbc");
  config += R"(
[can.ego]
speed = "WheelSpeeds.VehicleSpeed"
accel = "WheelSpeeds.LongitudinalAccel"
yaw_rate = "WheelSpeeds.YawRate"
accel_command = "Commands.AccelRequest"
steering_command = "Commands.RoadWheelAngleRequest"
[can.ego.steering]
signal = "SteeringWheel.WheelAngle"
sign = "SteeringWheel.WheelAngleSign"
)";
  const std::string ratio = "scale = 0.0625\n";
  std::ofstream(folder_ + "/lsred.toml", std::ios::trunc) << config << ratio;
  {
    auto check = start({"--check-config", "--no-dds"});
    EXPECT_EQ(check->wait_for_exit(seconds(20)), 0) << check->log();
    EXPECT_NE(check->log().find("ego speed = WheelSpeeds.VehicleSpeed in km/h, x 0.277778 to m/s"), std::string::npos)
        << check->log();
    EXPECT_NE(check->log().find("ego steering = SteeringWheel.WheelAngle in deg, negative when "
                                "SteeringWheel.WheelAngleSign = 1, x 0.00109083 to rad"),
              std::string::npos)
        << check->log();
  }
  std::ofstream(folder_ + "/lsred.toml", std::ios::trunc) << config;  // the steering ratio left out
  {
    auto check = start({"--check-config", "--no-dds"});
    EXPECT_EQ(check->wait_for_exit(seconds(20)), 2) << check->log();
    EXPECT_NE(check->log().find("steering = SteeringWheel.WheelAngle: its DBC range reaches 13.6136 rad, more than a "
                                "road wheel turns"),
              std::string::npos)
        << check->log();
  }
}

}  // namespace
}  // namespace lsre::daemon
