// MonitorTick over SensorInputs, fed through the very buffers the HAL threads
// write (a TripleBuffer per camera, the ego state's Seqlock, the CAN bus
// health), scripted tick by tick. These are the fault bits a lockstep replay
// cannot produce: a camera that never delivered, CAN bus-off, a disconnected
// interface, an ego state that is mid-write at every attempt. Each is FAULT
// with exactly its bits and its CAN summary, never SAFE, and the model comes
// back through its warm-up once the input is sound. The model's margins are
// set by hand (known_value_model) so that sound inputs are SAFE.
#include "lsre/daemon/monitor_tick.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "known_value_model.hpp"
#include "lsre/daemon/fault_flags.hpp"
#include "lsre/daemon/sensor_inputs.hpp"
#include "lsre/models/monitor.hpp"
#include "seqlock_test_peer.hpp"

namespace lsre::daemon {
namespace {

constexpr std::int64_t kPeriodNs = 100'000'000;
constexpr std::int64_t kEgoTimeoutNs = 200'000'000;
constexpr std::size_t kLeft = 1;

/// A model whose g_t and rollout margins are both 0.5: SAFE whenever it runs.
models::Model safe_model() {
  models::Model model = test::known_value_model(0.5F, 0.5F);
  model.metadata.state_band = {-0.1F, 0.1F};
  model.metadata.warning_band = {-0.1F, 0.1F};
  return model;
}

/// The HAL side, written by hand: what the camera threads and the CAN thread
/// would publish, and MonitorTick reading it as lsred's tick does.
class HandWiredTick {
 public:
  HandWiredTick() : model_(safe_model()), monitor_(model_) {
    const int side = model_.metadata.architecture.image_size;
    for (auto& camera : cameras_) camera = std::make_unique<rt::TripleBuffer<hal::CameraFrame>>(side, side);
    SensorSources sources;
    for (auto& camera : cameras_) sources.cameras.push_back(camera.get());
    sources.ego = &ego_;
    sources.can_bus = &bus_;
    bus_.connected.store(true);
    inputs_ = std::make_unique<SensorInputs>(sources, hal::CameraHealthLimits{}, kEgoTimeoutNs);
    tick_ = std::make_unique<MonitorTick>(monitor_, *inputs_);
  }

  /// One period: every camera but `silent_view` delivers a fresh, changing,
  /// well exposed frame, the ego state arrives fresh, then the tick runs.
  TickReport next_tick(std::size_t silent_view = kViewCount) {
    ++tick_count_;
    const std::int64_t now = static_cast<std::int64_t>(tick_count_) * kPeriodNs;
    for (std::size_t view = 0; view < cameras_.size(); ++view) {
      if (view == silent_view) continue;
      hal::CameraFrame& frame = cameras_[view]->write_buffer();
      std::fill(frame.pixels.begin(), frame.pixels.end(), static_cast<std::uint8_t>(60 + tick_count_ % 100));
      frame.capture_ns = now;
      frame.sequence = tick_count_;
      frame.summarise();
      cameras_[view]->publish();
    }
    if (!ego_held_mid_write_) {
      hal::EgoState state;
      state.values[0] = 10.0;  // speed, m/s
      state.received_ns.fill(now);
      ego_.store(state);
    }
    return tick_->run(tick_count_, now, 0);
  }

  void hold_ego_mid_write() {
    rt::SeqlockTestPeer<hal::EgoState>::begin_write(ego_);
    ego_held_mid_write_ = true;
  }
  void finish_ego_write() {
    rt::SeqlockTestPeer<hal::EgoState>::end_write(ego_);
    ego_held_mid_write_ = false;
  }
  hal::CanBusHealth& bus() { return bus_; }

 private:
  models::Model model_;
  models::Monitor monitor_;
  std::array<std::unique_ptr<rt::TripleBuffer<hal::CameraFrame>>, kViewCount> cameras_;
  rt::Seqlock<hal::EgoState> ego_;
  hal::CanBusHealth bus_;
  std::unique_ptr<SensorInputs> inputs_;
  std::unique_ptr<MonitorTick> tick_;
  std::uint64_t tick_count_ = 0;
  bool ego_held_mid_write_ = false;
};

/// A FAULT report with exactly `faults`: no assessment, full risk, warned.
void expect_fault(const TickReport& report, std::uint32_t faults, std::uint8_t summary) {
  EXPECT_EQ(report.state, models::RiskState::fault) << "tick " << report.tick;
  EXPECT_EQ(report.faults, faults) << "tick " << report.tick;
  EXPECT_EQ(summarise_faults(report.faults), summary) << "tick " << report.tick;
  EXPECT_TRUE(std::isnan(report.margin));
  EXPECT_TRUE(std::isnan(report.value));
  EXPECT_EQ(report.risk, 1.0F);
  EXPECT_TRUE(report.early_warning);
}

/// After a fault: exactly the warm-up's CAUTION ticks, then SAFE.
void expect_warm_up_then_safe(HandWiredTick& wiring) {
  for (int tick = 0; tick < MonitorTick::kWarmUpTicks; ++tick) {
    const TickReport report = wiring.next_tick();
    EXPECT_EQ(report.faults, 0U);
    EXPECT_EQ(report.state, models::RiskState::caution) << "warm-up tick " << tick;
    EXPECT_EQ(report.margin, 0.5F);
  }
  const TickReport settled = wiring.next_tick();
  EXPECT_EQ(settled.state, models::RiskState::safe);
  EXPECT_FALSE(settled.early_warning);
}

TEST(MonitorTickInputs, SoundInputsAreSafeOnceWarmedUp) {
  HandWiredTick wiring;
  expect_warm_up_then_safe(wiring);
  const TickReport report = wiring.next_tick();
  EXPECT_EQ(report.faults, 0U);
  for (std::size_t view = 0; view < kViewCount; ++view) {
    EXPECT_EQ(report.camera_faults[view], 0U);
    EXPECT_EQ(report.camera_age_ms[view], 0.0F) << "delivered this very tick";
  }
  EXPECT_EQ(report.ego_age_ms, 0.0F);
}

TEST(MonitorTickInputs, ACameraThatNeverDeliveredIsANoFrameFaultOfItsView) {
  HandWiredTick wiring;
  for (int tick = 0; tick < 3; ++tick) {
    const TickReport report = wiring.next_tick(kLeft);
    expect_fault(report, kFaultCameraLeft | kFaultCameraNoFrame, kSummaryCamera);
    EXPECT_EQ(report.camera_faults[kLeft], hal::kCameraNoFrame);
    EXPECT_EQ(report.camera_age_ms[kLeft], -1.0F) << "no frame has no age";
    EXPECT_EQ(report.camera_faults[0], 0U) << "the front camera is sound";
    EXPECT_EQ(report.camera_age_ms[0], 0.0F);
  }
  expect_warm_up_then_safe(wiring);
}

TEST(MonitorTickInputs, CanBusOffIsAFaultUntilTheControllerRecovers) {
  HandWiredTick wiring;
  expect_warm_up_then_safe(wiring);
  wiring.bus().bus_off.store(true);
  for (int tick = 0; tick < 3; ++tick) {
    expect_fault(wiring.next_tick(), kFaultCanBusOff, kSummaryCanBus);  // the last ego values are still fresh
  }
  wiring.bus().bus_off.store(false);
  expect_warm_up_then_safe(wiring);
}

TEST(MonitorTickInputs, ADisconnectedCanInterfaceIsAFault) {
  HandWiredTick wiring;
  expect_warm_up_then_safe(wiring);
  wiring.bus().connected.store(false);
  expect_fault(wiring.next_tick(), kFaultCanDisconnected, kSummaryCanBus);
  wiring.bus().bus_off.store(true);
  expect_fault(wiring.next_tick(), kFaultCanDisconnected | kFaultCanBusOff, kSummaryCanBus);
  wiring.bus().bus_off.store(false);
  wiring.bus().connected.store(true);
  expect_warm_up_then_safe(wiring);
}

TEST(MonitorTickInputs, AnEgoStateMidWriteAtEveryAttemptIsASnapshotFault) {
  HandWiredTick wiring;
  expect_warm_up_then_safe(wiring);
  wiring.hold_ego_mid_write();
  for (int tick = 0; tick < 3; ++tick) {
    const TickReport report = wiring.next_tick();
    expect_fault(report, kFaultSensorSnapshot, kSummaryOther);
    EXPECT_EQ(report.ego_age_ms, -1.0F) << "no consistent copy, so no age";
  }
  wiring.finish_ego_write();
  expect_warm_up_then_safe(wiring);
}

}  // namespace
}  // namespace lsre::daemon
