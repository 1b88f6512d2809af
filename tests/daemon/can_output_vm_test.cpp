// lsred's CAN output for real, in the SocketCAN VM: frames built by the
// daemon's RiskFrameEncoder and sent by SocketCan, as the publisher thread
// sends them, are received by can-utils' candump from vcan0; every CRC checks
// and the alive counter runs 0..14 without a gap. (lsred itself, with
// OpenCV and Cyclone DDS, is too large for the VM's initramfs.)
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>

#include "lsre/daemon/fault_flags.hpp"
#include "lsre/daemon/risk_frame.hpp"
#include "lsre/hal/candump_log.hpp"
#include "lsre/hal/socketcan.hpp"
#include "vm/candump_in_background.hpp"

namespace lsre::daemon {
namespace {

constexpr std::uint16_t kDataId = 0x1A0;

TEST(CanOutput, CandumpReceivesRiskFramesWhoseCrcAndCounterCheck) {
  const std::string path = "/tmp/candump-risk.log";
  constexpr int kFrames = 40;
  ASSERT_TRUE(test::start_candump("-n " + std::to_string(kFrames) + " vcan0,3A0:7FF", path)) << "candump did not bind";
  hal::SocketCan sender({"vcan0", {}, false, false});
  RiskFrameEncoder encoder(kDefaultRiskFrameId, kDataId);
  for (int i = 0; i < kFrames; ++i) {
    const auto state = static_cast<models::RiskState>(i % 4);
    const hal::CanFrame frame = encoder.encode(
        {state, i % 3 == 0, 0.01F * static_cast<float>(i), -0.02F * static_cast<float>(i), 0.025F * static_cast<float>(i),
         i % 4 == 3 ? kFaultCameraStale | kFaultCameraLeft : 0U, i % 5 == 0, false});
    ASSERT_EQ(sender.send(frame, 100'000'000), hal::CanSendStatus::sent);
  }
  const std::vector<hal::CandumpRecord> records = test::read_log_when_complete(path, kFrames);
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kFrames)) << std::ifstream(path).rdbuf();
  for (int i = 0; i < kFrames; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(records[i].frame.id, kDefaultRiskFrameId);
    const DecodedRiskFrame decoded = decode_risk_frame(records[i].frame, kDataId);
    EXPECT_TRUE(decoded.crc_ok);
    EXPECT_EQ(decoded.counter, i % 15);
    EXPECT_EQ(decoded.state, static_cast<models::RiskState>(i % 4));
    EXPECT_NEAR(decoded.margin, 0.01 * i, 0.0006);
    EXPECT_NEAR(decoded.value, -0.02 * i, 0.0006);
    EXPECT_EQ(decoded.fault_summary, i % 4 == 3 ? kSummaryCamera : 0);
    EXPECT_EQ(decoded.rollout_cut_short, i % 5 == 0);
    EXPECT_EQ(decoded.warning, i % 3 == 0);
  }
}

}  // namespace
}  // namespace lsre::daemon
