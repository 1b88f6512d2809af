// `lsre monitor --can` for real, in the SocketCAN VM: the monitor's own loop
// (watch_risk_frames) on vcan0 receives risk frames that lsred's encoder
// built and SocketCan sent, with a duplicate, a lost frame, a corrupt CRC and
// a silence among them, and names each in its output, in order.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "can_monitor.hpp"
#include "lsre/hal/socketcan.hpp"
#include "vm/candump_in_background.hpp"

namespace lsre::tools {
namespace {

constexpr std::uint16_t kDataId = 0x1A0;

/// Runs watch_risk_frames on vcan0 in a thread, writing into a temporary file.
class MonitorInBackground {
 public:
  explicit MonitorInBackground(const CanMonitorOptions& options) : out_(std::tmpfile()) {
    const int before = test::receivers_on_vcan0();
    thread_ = std::thread([this, options] { status_ = watch_risk_frames(options, interrupted_, out_); });
    for (int i = 0; i < 500 && test::receivers_on_vcan0() == before; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~MonitorInBackground() {
    if (thread_.joinable()) stop();
    std::fclose(out_);
  }
  /// Interrupts the monitor, waits for it; its exit status.
  int stop() {
    interrupted_.store(true);
    thread_.join();
    return status_;
  }
  /// Waits for the monitor to end on its own (--once, --seconds); its exit status.
  int join() {
    thread_.join();
    return status_;
  }
  [[nodiscard]] std::vector<std::string> lines() const {
    std::rewind(out_);
    std::vector<std::string> lines;
    char line[512];
    while (std::fgets(line, sizeof(line), out_) != nullptr) {
      std::string text(line);
      if (!text.empty() && text.back() == '\n') text.pop_back();
      lines.push_back(text);
    }
    return lines;
  }

 private:
  std::FILE* out_;
  std::atomic<bool> interrupted_{false};
  std::thread thread_;
  int status_ = -1;
};

CanMonitorOptions vcan0_options() {
  CanMonitorOptions options;
  options.interface = "vcan0";
  options.checks.data_id = kDataId;
  return options;
}

void send(hal::SocketCan& sender, const hal::CanFrame& frame) {
  ASSERT_EQ(sender.send(frame, 100'000'000), hal::CanSendStatus::sent);
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

TEST(CanMonitor, NamesARepeatALossACorruptFrameAndASilenceInOrder) {
  MonitorInBackground monitor(vcan0_options());
  hal::SocketCan sender({"vcan0", {}, false, false});
  daemon::RiskFrameEncoder encoder(daemon::kDefaultRiskFrameId, kDataId);
  int sent = 0;
  const auto next = [&] {
    const float step = static_cast<float>(sent++);
    return encoder.encode({models::RiskState::caution, sent % 2 == 0, 0.25F * step, -0.5F, 0.4F, 0, false, false});
  };
  hal::CanFrame last;
  for (int i = 0; i < 5; ++i) send(sender, last = next());  // counters 0..4
  send(sender, last);                                       // 4 again
  (void)next();                                             // 5, lost
  send(sender, next());                                     // 6
  hal::CanFrame corrupt = next();                           // 7
  corrupt.data[6] ^= 0x04U;
  send(sender, corrupt);
  for (int i = 0; i < 3; ++i) send(sender, next());             // 8 (one lost since 6: 7 was refused), 9, 10
  std::this_thread::sleep_for(std::chrono::milliseconds(450));  // timeout after 300 ms
  for (int i = 0; i < 2; ++i) send(sender, next());             // 11, 12
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(monitor.stop(), 1) << "checks failed, so the exit status says so";

  const std::vector<std::string> expected = {
      "counter  0  initial",
      "counter  1  ok       CAUTION WARNING  g +0.250  V -0.500  r 0.400  faults 0x00",
      "counter  2  ok       CAUTION          g +0.500",
      "counter  3  ok",
      "counter  4  ok",
      "counter  4  repeated",
      "counter  6  1 lost   CAUTION",
      "counter  7  wrong CRC",
      "counter  8  1 lost",
      "counter  9  ok",
      "counter 10  ok",
      "timeout: no usable frame for 300 ms",
      "counter 11  initial",
      "counter 12  ok",
      "frames 13: ok 9 (2 lost), initial 2, repeated 1, wrong sequence 0, wrong CRC 1, malformed 0; timeouts 1",
  };
  const std::vector<std::string> lines = monitor.lines();
  ASSERT_EQ(lines.size(), expected.size()) << [&] {
    std::string all;
    for (const std::string& line : lines) all += line + "\n";
    return all;
  }();
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(lines[i].rfind(expected[i], 0), 0U) << "line " << i << ": " << lines[i];
  }
}

TEST(CanMonitor, OnceWaitsForTheFirstUsableFrameAndPrintsItAsJson) {
  CanMonitorOptions options = vcan0_options();
  options.once = true;
  options.wait_s = 5.0;
  MonitorInBackground monitor(options);
  hal::SocketCan sender({"vcan0", {}, false, false});
  daemon::RiskFrameEncoder encoder(daemon::kDefaultRiskFrameId, kDataId);
  send(sender, encoder.encode({models::RiskState::unsafe, true, -1.5F, -0.75F, 0.9F, 0, true, false}));
  send(sender, encoder.encode({models::RiskState::unsafe, true, -1.25F, -0.5F, 0.8F, 0, false, true}));
  EXPECT_EQ(monitor.join(), 0);
  const std::vector<std::string> lines = monitor.lines();
  ASSERT_EQ(lines.size(), 1U);
  EXPECT_EQ(lines[0],
            "{\"counter\": 1, \"check\": \"ok\", \"state\": \"UNSAFE\", \"early_warning\": true, \"margin\": -1.25, "
            "\"value\": -0.5, \"risk\": 0.8, \"fault_summary\": 0, \"rollout_cut_short\": false, "
            "\"deadline_missed\": true}");
}

TEST(CanMonitor, AHealthyStreamExitsZero) {
  CanMonitorOptions options = vcan0_options();
  options.seconds = 0.3;
  MonitorInBackground monitor(options);
  hal::SocketCan sender({"vcan0", {}, false, false});
  daemon::RiskFrameEncoder encoder(daemon::kDefaultRiskFrameId, kDataId);
  // Frames until well after the monitor's end, so it never sees a silence.
  for (int i = 0; i < 60; ++i) {
    send(sender, encoder.encode({models::RiskState::safe, false, 1.0F, 0.5F, 0.0F, 0, false, false}));
  }
  EXPECT_EQ(monitor.join(), 0);
  const std::vector<std::string> lines = monitor.lines();
  ASSERT_GE(lines.size(), 3U);
  EXPECT_EQ(lines[0], "counter  0  initial");
  EXPECT_EQ(lines[1].rfind("counter  1  ok       SAFE", 0), 0U) << lines[1];
  EXPECT_NE(
      lines.back().find(" (0 lost), initial 1, repeated 0, wrong sequence 0, wrong CRC 0, malformed 0; timeouts 0"),
      std::string::npos)
      << lines.back();
}

}  // namespace
}  // namespace lsre::tools
