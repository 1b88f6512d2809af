// The receiving side of the risk frame: frames from lsred's own encoder pass
// as ok through a counter wrap; a repeated, skipped or jumped counter, a bad
// CRC, another data id or CAN id, a frame the sender never sends and a
// silence each get their own status and count, and none of them is usable;
// after a broken sequence or a timeout the next frame is only initial.
#include "lsre/daemon/risk_frame_receiver.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "allocation_counter.hpp"

namespace lsre::daemon {
namespace {

constexpr std::uint16_t kDataId = 0x1A0;
constexpr std::int64_t kPeriodNs = 100'000'000;

class RiskFrameReceiverTest : public ::testing::Test {
 protected:
  /// The next frame lsred would send, with values that change each time.
  hal::CanFrame next_frame() {
    const float step = static_cast<float>(sent_++);
    return encoder_.encode({models::RiskState::caution, false, 0.1F * step, -0.01F * step, 0.2F, 0, false, false});
  }
  /// Receives `frame` one period after the last one.
  RiskFrameCheck receive(const hal::CanFrame& frame) {
    now_ns_ += kPeriodNs;
    return receiver_.receive(frame, now_ns_);
  }

  RiskFrameEncoder encoder_{kDefaultRiskFrameId, kDataId};
  RiskFrameReceiver receiver_{RiskFrameReceiverSettings{}, 0};
  std::int64_t now_ns_ = 0;
  int sent_ = 0;
};

TEST_F(RiskFrameReceiverTest, LsredsFramesAreOkThroughTheCounterWrapAfterAnInitialOne) {
  const RiskFrameCheck first = receive(next_frame());
  EXPECT_EQ(first.status, RiskFrameStatus::initial);
  EXPECT_FALSE(first.usable()) << "one frame does not show the sender is alive";
  for (int i = 1; i < 40; ++i) {  // the counter wraps 14 -> 0 twice
    SCOPED_TRACE(i);
    const RiskFrameCheck check = receive(next_frame());
    EXPECT_EQ(check.status, RiskFrameStatus::ok);
    EXPECT_TRUE(check.usable());
    EXPECT_EQ(check.frame.counter, i % 15);
    EXPECT_NEAR(check.frame.margin, 0.1 * i, 0.0006);
  }
  EXPECT_EQ(receiver_.counts().ok, 39U);
  EXPECT_EQ(receiver_.counts().initial, 1U);
  EXPECT_EQ(receiver_.counts().failures(), 0U);
}

TEST_F(RiskFrameReceiverTest, ARepeatedCounterIsNotUsableAndTheNextInSequenceIs) {
  ASSERT_EQ(receive(next_frame()).status, RiskFrameStatus::initial);
  const hal::CanFrame frame = next_frame();
  ASSERT_EQ(receive(frame).status, RiskFrameStatus::ok);
  const RiskFrameCheck again = receive(frame);
  EXPECT_EQ(again.status, RiskFrameStatus::repeated);
  EXPECT_FALSE(again.usable());
  EXPECT_EQ(receive(next_frame()).status, RiskFrameStatus::ok);
  EXPECT_EQ(receiver_.counts().repeated, 1U);
}

TEST_F(RiskFrameReceiverTest, ASkippedFrameIsCountedLostAndAJumpBreaksTheSequence) {
  ASSERT_EQ(receive(next_frame()).status, RiskFrameStatus::initial);
  (void)next_frame();  // lost on the bus
  const RiskFrameCheck after_one_lost = receive(next_frame());
  EXPECT_EQ(after_one_lost.status, RiskFrameStatus::ok_some_lost);
  EXPECT_EQ(after_one_lost.lost, 1);
  EXPECT_TRUE(after_one_lost.usable()) << "max_counter_step 2 tolerates one lost frame";
  for (int i = 0; i < 2; ++i) (void)next_frame();  // two lost: a step of 3
  const RiskFrameCheck jumped = receive(next_frame());
  EXPECT_EQ(jumped.status, RiskFrameStatus::wrong_sequence);
  EXPECT_FALSE(jumped.usable());
  EXPECT_EQ(receive(next_frame()).status, RiskFrameStatus::ok) << "the jump is the new reference";
  EXPECT_EQ(receiver_.counts().lost, 1U);
  EXPECT_EQ(receiver_.counts().wrong_sequence, 1U);
}

TEST_F(RiskFrameReceiverTest, ALossAcrossTheWrapIsAStepOfTwo) {
  for (int i = 0; i < 14; ++i) (void)receive(next_frame());  // counters 0..13
  (void)next_frame();                                        // 14, lost
  const RiskFrameCheck check = receive(next_frame());        // 0
  EXPECT_EQ(check.frame.counter, 0);
  EXPECT_EQ(check.status, RiskFrameStatus::ok_some_lost);
  EXPECT_EQ(check.lost, 1);
}

TEST_F(RiskFrameReceiverTest, ARestartedSenderIsAWrongSequenceThenOk) {
  for (int i = 0; i < 7; ++i) (void)receive(next_frame());
  RiskFrameEncoder restarted(kDefaultRiskFrameId, kDataId);  // counts from 0 again
  const RiskFrameContent content{models::RiskState::safe, false, 1.0F, 1.0F, 0.0F, 0, false, false};
  EXPECT_EQ(receive(restarted.encode(content)).status, RiskFrameStatus::wrong_sequence);
  EXPECT_EQ(receive(restarted.encode(content)).status, RiskFrameStatus::ok);
}

TEST_F(RiskFrameReceiverTest, AWrongCrcAnotherDataIdOrIdAndANeverSentFrameAreRefused) {
  ASSERT_EQ(receive(next_frame()).status, RiskFrameStatus::initial);
  hal::CanFrame corrupt = next_frame();
  corrupt.data[4] ^= 0x01U;
  EXPECT_EQ(receive(corrupt).status, RiskFrameStatus::wrong_crc);
  RiskFrameEncoder other_data_id(kDefaultRiskFrameId, kDataId + 1);
  (void)other_data_id.encode({});
  (void)other_data_id.encode({});
  EXPECT_EQ(receive(other_data_id.encode({})).status, RiskFrameStatus::wrong_crc) << "counter 2 is in sequence";
  RiskFrameEncoder other_id(kDefaultRiskFrameId + 1, kDataId);
  const RiskFrameCheck wrong_id = receive(other_id.encode({}));
  EXPECT_EQ(wrong_id.status, RiskFrameStatus::malformed);
  EXPECT_EQ(std::string(wrong_id.problem), "another CAN id than the risk frame's");
  hal::CanFrame fd = next_frame();
  fd.fd = true;
  EXPECT_EQ(receive(fd).status, RiskFrameStatus::malformed);
  hal::CanFrame risk_out_of_range = next_frame();
  risk_out_of_range.data[6] = 252;
  risk_out_of_range.data[0] = risk_frame_crc(risk_out_of_range.data.data(), kDataId);
  const RiskFrameCheck out_of_range = receive(risk_out_of_range);
  EXPECT_EQ(out_of_range.status, RiskFrameStatus::malformed);
  EXPECT_EQ(std::string(out_of_range.problem), "risk byte above 250 (1.0)");
  // None of the refused frames moved the sequence: counter 4 follows 0 by a
  // jump of four (the refused ones took 1..3).
  EXPECT_EQ(receive(next_frame()).status, RiskFrameStatus::wrong_sequence);
  const RiskFrameCounts& counts = receiver_.counts();
  EXPECT_EQ(counts.wrong_crc, 2U);
  EXPECT_EQ(counts.malformed, 3U);
  EXPECT_EQ(counts.frames(), 7U);
}

TEST_F(RiskFrameReceiverTest, SilenceTimesOutOnceAndTheNextFrameIsInitial) {
  ASSERT_EQ(receive(next_frame()).status, RiskFrameStatus::initial);
  ASSERT_EQ(receive(next_frame()).status, RiskFrameStatus::ok);
  EXPECT_EQ(receiver_.check_timeout(now_ns_ + 299'000'000), RiskFrameStatus::waiting);
  EXPECT_EQ(receiver_.check_timeout(now_ns_ + 300'000'000), RiskFrameStatus::timeout);
  EXPECT_EQ(receiver_.check_timeout(now_ns_ + 900'000'000), RiskFrameStatus::waiting) << "one silence, one timeout";
  now_ns_ += 900'000'000;
  EXPECT_EQ(receive(next_frame()).status, RiskFrameStatus::initial) << "in sequence, but after a silence";
  EXPECT_EQ(receiver_.check_timeout(now_ns_), RiskFrameStatus::waiting) << "still no usable frame, same silence";
  EXPECT_EQ(receive(next_frame()).status, RiskFrameStatus::ok) << "the initial frame is the reference";
  EXPECT_EQ(receiver_.counts().timeouts, 1U);
}

TEST_F(RiskFrameReceiverTest, AFrozenSenderTimesOutThoughFramesKeepComing) {
  ASSERT_EQ(receive(next_frame()).status, RiskFrameStatus::initial);
  const hal::CanFrame frozen = next_frame();
  ASSERT_EQ(receive(frozen).status, RiskFrameStatus::ok);
  bool timed_out = false;
  for (int i = 0; i < 5; ++i) {
    EXPECT_FALSE(receive(frozen).usable());  // repeated, or initial after the timeout
    timed_out = timed_out || receiver_.check_timeout(now_ns_) == RiskFrameStatus::timeout;
  }
  EXPECT_TRUE(timed_out) << "the timeout runs from the last usable frame";
}

TEST_F(RiskFrameReceiverTest, ASenderThatNeverSpeaksTimesOut) {
  EXPECT_EQ(receiver_.check_timeout(100'000'000), RiskFrameStatus::waiting);
  EXPECT_EQ(receiver_.check_timeout(300'000'000), RiskFrameStatus::timeout);
}

TEST_F(RiskFrameReceiverTest, NoStepAllowsLossWhenMaxCounterStepIsOne) {
  RiskFrameReceiverSettings strict;
  strict.max_counter_step = 1;
  RiskFrameReceiver receiver(strict, 0);
  ASSERT_EQ(receiver.receive(next_frame(), 1).status, RiskFrameStatus::initial);
  (void)next_frame();
  EXPECT_EQ(receiver.receive(next_frame(), 2).status, RiskFrameStatus::wrong_sequence);
}

TEST_F(RiskFrameReceiverTest, CheckingAllocatesNothing) {
  std::vector<hal::CanFrame> frames;
  for (int i = 0; i < 20; ++i) frames.push_back(next_frame());
  frames[5].data[3] ^= 0x10U;
  test::AllocationCounter counter;
  for (const hal::CanFrame& frame : frames) {
    (void)receive(frame);
    (void)receiver_.check_timeout(now_ns_);
  }
  EXPECT_EQ(counter.allocations_on_this_thread(), 0U);
  EXPECT_EQ(receiver_.counts().frames(), 20U);
}

TEST(RiskFrameStatusName, EveryStatusHasAName) {
  for (int status = 0; status <= static_cast<int>(RiskFrameStatus::waiting); ++status) {
    EXPECT_STRNE(risk_frame_status_name(static_cast<RiskFrameStatus>(status)), "unknown") << status;
  }
  EXPECT_STREQ(risk_frame_status_name(RiskFrameStatus::wrong_crc), "wrong CRC");
}

}  // namespace
}  // namespace lsre::daemon
