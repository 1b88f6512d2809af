// The daemon's real wiring in lockstep, in this process: replay sources
// (image folders, a candump log), Monitor, the publisher thread with DDS on
// loopback. Its reports equal Monitor run directly on the clip, bit for bit;
// its tick allocates nothing over 1000 ticks; broken inputs give FAULT with
// their reason, and the model restarts with its warm-up after them; the
// config's hysteresis overrides reach the Monitor; bad files stop start-up
// naming the file.
#include "lsre/daemon/daemon.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>

#include "allocation_counter.hpp"
#include "known_value_model.hpp"
#include "lsre/config/config_error.hpp"
#include "lsre/daemon/daemon_config.hpp"
#include "lsre/daemon/fault_flags.hpp"
#include "lsre/daemon/monitor_tick.hpp"
#include "lsre/hal/candump_replay.hpp"
#include "lsre/hal/dbc.hpp"
#include "lsre/hal/ego_state.hpp"
#include "lsre/hal/rgb_image.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/models/monitor.hpp"
#include "test_clip.hpp"

namespace lsre::daemon {
namespace {

/// The fastest of a few Monitor steps of `model` on this machine.
std::int64_t fastest_step_ns(const models::Model& model) {
  models::Monitor monitor(model);
  const models::ModelArchitecture& a = model.metadata.architecture;
  const std::vector<std::uint8_t> image(static_cast<std::size_t>(a.image_size * a.image_size * 3), 128);
  const std::vector<const std::uint8_t*> views(static_cast<std::size_t>(a.view_count()), image.data());
  const std::vector<float> ego(static_cast<std::size_t>(a.ego_dim), 0.0F),
      action(static_cast<std::size_t>(a.action_dim));
  std::int64_t fastest = std::numeric_limits<std::int64_t>::max();
  for (int i = 0; i < 5; ++i) {
    fastest = std::min(fastest, monitor.step({views, ego, action, {}, 0}).timings.total_ns);
  }
  return fastest;
}

/// Monitor fed by hand from a clip, as lsred's lockstep replay feeds it (no
/// daemon): frame f's images as RGB and the ego state decoded from the CAN log
/// up to frame f's time. Frames must come in increasing order.
class HandFedMonitor {
 public:
  HandFedMonitor(const std::string& clip, const std::string& model)
      : clip_(clip),
        monitor_(models::load_model(model)),
        database_(hal::load_dbc(LSRE_CONFIG_DIR "/ego.dbc")),
        ego_(database_, hal::default_ego_mapping()),
        can_(clip + "/can.log", [this](const hal::CanFrame& frame) { ego_.on_frame(frame); }) {}

  models::RiskReport step(int frame) {
    can_.advance_to(can_.first_log_time_ns() + frame * 100'000'000LL);
    std::vector<hal::RgbImage> images;
    std::vector<const std::uint8_t*> pointers;
    for (const char* view : {"front", "left", "right", "rear"}) {
      char name[16];
      std::snprintf(name, sizeof(name), "%06d.png", frame);
      images.push_back(hal::read_rgb_image(clip_ + "/cam/" + view + "/" + name));
    }
    for (const hal::RgbImage& image : images) pointers.push_back(image.pixels.data());
    const hal::EgoState state = ego_.state().load();
    const float ego_values[4] = {static_cast<float>(state.values[0]), static_cast<float>(state.values[1]),
                                 static_cast<float>(state.values[2]), static_cast<float>(state.values[3])};
    const float action[2] = {static_cast<float>(state.values[4]), static_cast<float>(state.values[5])};
    return monitor_.step({pointers, ego_values, action, {}, 0});
  }

 private:
  std::string clip_;
  models::Monitor monitor_;
  hal::DbcDatabase database_;
  hal::EgoStateDecoder ego_;
  hal::CandumpReplay can_;
};

class DaemonLockstep : public ::testing::Test {
 protected:
  void prepare(const test::TestClipOptions& clip_options, const std::string& extra = "", bool dds = false) {
    folder_ = test::fresh_test_folder(::testing::UnitTest::GetInstance()->current_test_info()->name());
    clip_ = folder_ + "/clip";
    model_ = folder_ + "/model.safetensors";
    test::write_test_clip(clip_, clip_options);
    test::write_test_model(model_);
    test::write_test_config(folder_ + "/lsred.toml", clip_, model_, extra, test::test_dds_domain(60, 40));
    config_ = load_daemon_config(folder_ + "/lsred.toml");
    options_.lockstep = true;
    options_.publish_dds = dds;
    options_.on_report = [this](const TickReport& report) {
      const std::lock_guard<std::mutex> lock(mutex_);
      reports_.push_back(report);
    };
  }
  void TearDown() override { std::filesystem::remove_all(folder_); }

  /// Replays the prepared clip in lockstep and returns its tick reports; the
  /// replay ran one tick per frame it reports.
  std::vector<TickReport> run_clip() {
    Daemon daemon(config_, options_);
    const std::uint64_t frames = daemon.run_lockstep();
    std::vector<TickReport> ticks = tick_reports();
    EXPECT_EQ(ticks.size(), frames);
    return ticks;
  }

  /// The reports of ticks (not the start-up and stopping ones).
  std::vector<TickReport> tick_reports() {
    const std::lock_guard<std::mutex> lock(mutex_);
    std::vector<TickReport> ticks;
    for (const TickReport& report : reports_) {
      if ((report.faults & kFaultNotRunning) == 0) ticks.push_back(report);
    }
    return ticks;
  }

  std::string folder_, clip_, model_;
  DaemonConfig config_;
  DaemonOptions options_;
  std::mutex mutex_;
  std::vector<TickReport> reports_;
};

TEST_F(DaemonLockstep, ReportsEqualMonitorRunDirectlyOnTheClipBitForBit) {
  prepare({.frames = 30});
  const std::vector<TickReport> reports = run_clip();
  ASSERT_EQ(reports.size(), 30U);
  {  // Before the first tick and after the last, lsred says it is not running: FAULT, no assessment.
    const std::lock_guard<std::mutex> lock(mutex_);
    ASSERT_EQ(reports_.size(), 32U);
    for (const TickReport* edge : {&reports_.front(), &reports_.back()}) {
      EXPECT_EQ(edge->faults, kFaultNotRunning);
      EXPECT_EQ(edge->state, models::RiskState::fault);
      EXPECT_TRUE(std::isnan(edge->margin) && std::isnan(edge->value));
    }
    EXPECT_EQ(reports_.front().tick, 0U);
    EXPECT_EQ(reports_.back().tick, 31U) << "the stopping report follows the last tick";
  }

  // Monitor by hand: the same images and ego frames, no daemon.
  HandFedMonitor monitor(clip_, model_);
  for (int frame = 0; frame < 30; ++frame) {
    SCOPED_TRACE(frame);
    const models::RiskReport expected = monitor.step(frame);
    const TickReport& got = reports[static_cast<std::size_t>(frame)];
    EXPECT_EQ(got.tick, static_cast<std::uint64_t>(frame + 1)) << "tick 0 is the start-up report";
    EXPECT_EQ(got.faults, 0U);
    EXPECT_EQ(std::memcmp(&got.margin, &expected.margin, sizeof(float)), 0) << got.margin << " vs " << expected.margin;
    EXPECT_EQ(std::memcmp(&got.value, &expected.value, sizeof(float)), 0) << got.value << " vs " << expected.value;
    EXPECT_EQ(std::memcmp(&got.risk, &expected.risk, sizeof(float)), 0);
    // The first ticks warm the latent state up: SAFE is said as CAUTION there.
    const bool warming_up = frame < MonitorTick::kWarmUpTicks;
    EXPECT_EQ(got.state,
              warming_up && expected.state == models::RiskState::safe ? models::RiskState::caution : expected.state);
    EXPECT_EQ(got.rollout_steps, expected.steps);
    EXPECT_FALSE(got.rollout_cut_short);
  }
}

TEST_F(DaemonLockstep, TheTickAllocatesNothingOver1000TicksOfTheRealWiring) {
  // CAN falls silent for 10 s (FAULT, then a model reset on recovery), and
  // the rollout is cut half-way through each tick: every path of the tick
  // runs. Half of this machine's own step time, so that a faster or a busier
  // machine cuts it too. The recorder is on: the tick hands it every tick.
  prepare({.frames = 1000, .can_gap_from = 30.0, .can_gap_to = 40.0}, "[recorder]\nenabled = true\nspool = \"spool\"\n",
          /*dds=*/true);
  options_.lockstep_rollout_budget_ns = fastest_step_ns(models::load_model(model_)) / 2;
  Daemon daemon(config_, options_);
  daemon.start();
  std::uint64_t allocations = 0;
  std::uint64_t ticks = 0;
  for (std::uint64_t frame = 0; daemon.step_sources(frame); ++frame) {  // decoding images allocates: not counted
    rt::Tick tick;
    tick.index = frame;
    tick.start_ns = rt::monotonic_now_ns();
    const test::AllocationCounter counter;
    daemon.tick(tick, daemon.lockstep_time_ns(frame));
    allocations += counter.allocations_on_this_thread();
    ++ticks;
    // Leave the publisher time to drain the ring, as 100 ms periods would.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (daemon.reports_published() + 8 < ticks + 1) {
      ASSERT_LT(std::chrono::steady_clock::now(), give_up) << "the publisher stopped draining at tick " << frame;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  daemon.stop();
  EXPECT_EQ(ticks, 1000U);
  EXPECT_EQ(allocations, 0U) << "the tick allocated";
  EXPECT_EQ(daemon.reports_dropped(), 0U);
  const std::vector<TickReport> reports = tick_reports();
  ASSERT_EQ(reports.size(), 1000U);
  const auto count = [&](auto predicate) { return std::count_if(reports.begin(), reports.end(), predicate); };
  EXPECT_GT(count([](const TickReport& r) { return r.faults == kFaultEgoStale; }), 90) << "the CAN gap";
  EXPECT_GT(count([](const TickReport& r) { return r.faults == 0; }), 800) << "the model ran on sound inputs";
  EXPECT_EQ(reports[420].faults, 0U) << "and again after the gap, from a reset";
  EXPECT_GT(count([](const TickReport& r) { return r.rollout_cut_short; }), 0) << "the anytime rollout was cut";
}

TEST_F(DaemonLockstep, AFrozenCameraIsAFaultWithItsReason) {
  prepare({.frames = 20, .frozen_from = 5});
  const std::vector<TickReport> reports = run_clip();
  ASSERT_EQ(reports.size(), 20U);
  EXPECT_EQ(reports[4].faults, 0U);
  // Frames 5.. repeat frame 5: the fifth identical frame in a row is frozen.
  const TickReport& frozen = reports[10];
  EXPECT_EQ(frozen.state, models::RiskState::fault);
  EXPECT_EQ(frozen.faults, kFaultCameraFront | kFaultCameraFrozen);
  EXPECT_EQ(frozen.camera_faults[0], hal::kCameraFrozen);
  EXPECT_TRUE(std::isnan(frozen.margin)) << "no assessment on a broken input";
}

TEST_F(DaemonLockstep, CanSilenceIsAnEgoStaleFaultNeverSafe) {
  prepare({.frames = 20, .can_seconds = 0.5});
  const std::vector<TickReport> reports = run_clip();
  ASSERT_EQ(reports.size(), 20U);
  EXPECT_EQ(reports[5].faults, 0U) << "at 0.5 s the last CAN frames are fresh";
  for (std::size_t frame = 8; frame < 20; ++frame) {  // beyond 0.5 s + the 200 ms timeout
    EXPECT_EQ(reports[frame].state, models::RiskState::fault) << frame;
    EXPECT_EQ(reports[frame].faults, kFaultEgoStale) << frame;
    EXPECT_GT(reports[frame].ego_age_ms, 200.0F);
  }
}

/// A model with g_t = 0.5 and V_t = -0.22 on every tick (tests/support/known_value_model.hpp),
/// both bands [-0.1, 0.1]: safe now, warned.
void write_known_value_model(const std::string& path) {
  models::Model model = test::known_value_model(0.5F, -0.25F);
  model.metadata.state_band = {-0.1F, 0.1F};
  model.metadata.warning_band = {-0.1F, 0.1F};
  models::save_model(path, model);
}

// lsred.toml's [hysteresis] overrides are what the Monitor's bands become:
// the same model and clip give CAUTION (warned) with the file's bands, SAFE
// with a warning band below V_t, UNSAFE with a state band above g_t.
TEST_F(DaemonLockstep, TheConfigsHysteresisOverridesReachTheMonitor) {
  const auto states_after_warm_up = [this](const std::string& extra) {
    reports_.clear();
    prepare({.frames = 12}, extra);
    write_known_value_model(model_);
    config_ = load_daemon_config(folder_ + "/lsred.toml");
    std::vector<TickReport> reports = run_clip();
    EXPECT_EQ(reports.size(), 12U);
    for (const TickReport& report : reports) {
      EXPECT_EQ(report.faults, 0U);
      EXPECT_EQ(report.margin, 0.5F);
    }
    reports.erase(reports.begin(), reports.begin() + MonitorTick::kWarmUpTicks);
    return reports;
  };
  for (const TickReport& report : states_after_warm_up("")) {
    EXPECT_EQ(report.state, models::RiskState::caution) << "the model file's bands: warned";
    EXPECT_TRUE(report.early_warning);
  }
  for (const TickReport& report :
       states_after_warm_up("[hysteresis]\nwarning_theta_low = -0.5\nwarning_theta_high = -0.4\n")) {
    EXPECT_EQ(report.state, models::RiskState::safe) << "V_t = -0.22 is above the overriding warning band";
    EXPECT_FALSE(report.early_warning);
  }
  for (const TickReport& report :
       states_after_warm_up("[hysteresis]\nstate_theta_low = 0.6\nstate_theta_high = 0.7\n")) {
    EXPECT_EQ(report.state, models::RiskState::unsafe) << "g_t = 0.5 is below the overriding state band";
    EXPECT_FLOAT_EQ(report.risk, 0.25F);
  }
}

// After a fault the model restarts from a reset latent state, and its first
// ticks are warm-up: five ticks that say CAUTION where the Monitor says SAFE,
// then SAFE. CAN is silent from 1.0 to 2.0 s of a 4 s clip.
TEST_F(DaemonLockstep, AfterAFaultTheModelRestartsWithFiveWarmUpTicks) {
  prepare({.frames = 40, .can_gap_from = 1.0, .can_gap_to = 2.0},
          "[hysteresis]\nwarning_theta_low = -0.5\nwarning_theta_high = -0.4\n");
  write_known_value_model(model_);
  const std::vector<TickReport> reports = run_clip();
  ASSERT_EQ(reports.size(), 40U);
  const auto state_at = [&](std::size_t frame) { return reports[frame].state; };
  for (std::size_t frame = 0; frame < 5; ++frame) EXPECT_EQ(state_at(frame), models::RiskState::caution) << frame;
  EXPECT_EQ(state_at(5), models::RiskState::safe);
  // The fault: from the CAN timeout (200 ms into the gap) until frames come again.
  std::size_t first_fault = 0, last_fault = 0;
  for (std::size_t frame = 0; frame < reports.size(); ++frame) {
    if (reports[frame].faults == 0) continue;
    EXPECT_EQ(reports[frame].faults, kFaultEgoStale) << frame;
    EXPECT_EQ(state_at(frame), models::RiskState::fault) << frame;
    EXPECT_TRUE(reports[frame].early_warning) << frame << ": a FAULT warns";
    if (first_fault == 0) first_fault = frame;
    last_fault = frame;
  }
  ASSERT_GT(first_fault, 10U);
  ASSERT_LT(last_fault, 25U);
  for (std::size_t frame = first_fault; frame <= last_fault; ++frame) EXPECT_NE(reports[frame].faults, 0U) << frame;
  // Recovery: five CAUTION ticks, then SAFE to the end.
  for (std::size_t frame = last_fault + 1; frame < last_fault + 6; ++frame) {
    EXPECT_EQ(state_at(frame), models::RiskState::caution) << frame << ": warming up after the fault";
    EXPECT_EQ(reports[frame].faults, 0U);
  }
  for (std::size_t frame = last_fault + 6; frame < reports.size(); ++frame) {
    EXPECT_EQ(state_at(frame), models::RiskState::safe) << frame;
  }
}

// After a fault the model starts again from a reset latent state: from the
// first sound tick on, the daemon's margins are those of a fresh Monitor fed
// from that frame, bit for bit (one that had carried its state over the gap
// would differ).
TEST_F(DaemonLockstep, AfterAFaultTheModelStartsFromAResetState) {
  prepare({.frames = 30, .can_gap_from = 1.0, .can_gap_to = 2.0});
  const std::vector<TickReport> reports = run_clip();
  ASSERT_EQ(reports.size(), 30U);
  std::size_t first_sound = 0;
  for (std::size_t frame = 0; frame < reports.size(); ++frame) {
    if (reports[frame].faults != 0) first_sound = frame + 1;
  }
  ASSERT_GT(first_sound, 10U) << "the gap made faults";
  ASSERT_LT(first_sound, 25U);
  HandFedMonitor fresh(clip_, model_);
  HandFedMonitor carried_over(clip_, model_);
  for (int frame = 0; frame < static_cast<int>(first_sound); ++frame) {
    if (reports[static_cast<std::size_t>(frame)].faults == 0) (void)carried_over.step(frame);
  }
  bool differs_from_carried_over = false;
  for (int frame = static_cast<int>(first_sound); frame < 30; ++frame) {
    const TickReport& got = reports[static_cast<std::size_t>(frame)];
    const models::RiskReport expected = fresh.step(frame);
    EXPECT_EQ(std::memcmp(&got.margin, &expected.margin, sizeof(float)), 0) << frame;
    EXPECT_EQ(std::memcmp(&got.value, &expected.value, sizeof(float)), 0) << frame;
    differs_from_carried_over = differs_from_carried_over || carried_over.step(frame).margin != got.margin;
  }
  EXPECT_TRUE(differs_from_carried_over) << "the test needs a state that carries over";
}

// A camera whose recording ends before the others' is a camera that stopped
// delivering: once its last frame is older than its timeout, FAULT naming the
// view and the kind, no assessment, never SAFE; the replay goes on to the
// other cameras' end.
TEST_F(DaemonLockstep, ACameraThatStopsDeliveringIsAStaleFault) {
  prepare({.frames = 30, .front_frames = 10});
  const std::vector<TickReport> reports = run_clip();
  ASSERT_EQ(reports.size(), 30U);
  EXPECT_EQ(reports[9].faults, 0U);
  for (std::size_t frame = 20; frame < 30; ++frame) {
    const TickReport& stale = reports[frame];
    EXPECT_EQ(stale.state, models::RiskState::fault) << frame;
    EXPECT_EQ(stale.faults, kFaultCameraFront | kFaultCameraStale) << frame;
    EXPECT_EQ(stale.camera_faults[0], hal::kCameraStale) << frame;
    EXPECT_EQ(stale.camera_faults[1], 0U) << frame;
    EXPECT_NEAR(stale.camera_age_ms[0], (frame - 9) * 100.0F, 1.0F) << frame << ": its last frame, 0.9 s in";
    EXPECT_TRUE(std::isnan(stale.margin)) << "no assessment on a broken input";
  }
}

// A camera folder with no image stops start-up naming it (a replay that could
// only ever say FAULT for that view is a mistake in the recording).
TEST_F(DaemonLockstep, ACameraFolderWithNoImageStopsStartUpNamingIt) {
  prepare({.frames = 10, .front_frames = 0});
  try {
    Daemon daemon(config_, options_);
    FAIL() << "an empty camera folder was accepted";
  } catch (const std::exception& error) {
    EXPECT_NE(std::string(error.what()).find("/cam/front: no .png or .jpg images"), std::string::npos) << error.what();
  }
}

// A black image is an exposure fault on its view; the fault holds while the
// images stay black (identical black frames are also frozen from the fifth).
TEST_F(DaemonLockstep, ABlackCameraIsAnExposureFault) {
  prepare({.frames = 12, .black_from = 6});
  const std::vector<TickReport> reports = run_clip();
  ASSERT_EQ(reports.size(), 12U);
  EXPECT_EQ(reports[5].faults, 0U);
  EXPECT_EQ(reports[6].faults, kFaultCameraFront | kFaultCameraExposure);
  EXPECT_EQ(reports[6].camera_faults[0], hal::kCameraBlack);
  for (std::size_t frame = 6; frame < 12; ++frame) {
    EXPECT_EQ(reports[frame].state, models::RiskState::fault) << frame;
    EXPECT_NE(reports[frame].faults & kFaultCameraExposure, 0U) << frame;
  }
}

// One image of the wrong size: FAULT on that tick only; the next sound frame
// restarts the model, warming up.
TEST_F(DaemonLockstep, AnImageOfAnotherSizeIsAWrongSizeFaultForItsTick) {
  prepare({.frames = 12, .small_front_frame = 7});
  const std::vector<TickReport> reports = run_clip();
  ASSERT_EQ(reports.size(), 12U);
  EXPECT_EQ(reports[6].faults, 0U);
  EXPECT_EQ(reports[7].state, models::RiskState::fault);
  EXPECT_EQ(reports[7].faults, kFaultCameraFront | kFaultCameraWrongSize);
  EXPECT_EQ(reports[8].faults, 0U) << "the next frame is sound";
  EXPECT_NE(reports[8].state, models::RiskState::safe) << "warming up after the fault";
}

// A CAN value beyond its DBC range is an out-of-range fault, never an
// assessment on it; the value is refused, so once the last sound one is older
// than its timeout (200 ms) the quantity is stale too.
TEST_F(DaemonLockstep, AnEgoValueBeyondItsDbcRangeIsAnOutOfRangeFault) {
  prepare({.frames = 20, .speed_out_of_range_from = 1.0});
  const std::vector<TickReport> reports = run_clip();
  ASSERT_EQ(reports.size(), 20U);
  EXPECT_EQ(reports[9].faults, 0U);
  EXPECT_EQ(reports[11].faults, kFaultEgoOutOfRange) << "1.1 s: the last sound speed is 120 ms old";
  for (std::size_t frame = 11; frame < 20; ++frame) {
    EXPECT_EQ(reports[frame].state, models::RiskState::fault) << frame;
    EXPECT_NE(reports[frame].faults & kFaultEgoOutOfRange, 0U) << frame;
    EXPECT_EQ(reports[frame].faults & ~(kFaultEgoOutOfRange | kFaultEgoStale), 0U) << frame;
    EXPECT_TRUE(std::isnan(reports[frame].margin)) << frame;
  }
  EXPECT_EQ(reports[19].faults, kFaultEgoOutOfRange | kFaultEgoStale);
}

TEST_F(DaemonLockstep, ACorruptModelOrAWrongChecksumStopsStartUpNamingTheFile) {
  prepare({.frames = 2});
  {
    std::fstream file(model_, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(3);
    file.put('\x7f');  // the header length now points past the end
  }
  try {
    Daemon daemon(config_, options_);
    FAIL() << "started with a corrupt model";
  } catch (const std::exception& error) {
    EXPECT_NE(std::string(error.what()).find(model_), std::string::npos) << error.what();
  }
  config_.model.sha256 = std::string(64, 'a');
  try {
    Daemon daemon(config_, options_);
    FAIL() << "started with a model whose SHA-256 does not match";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("SHA-256 is"), std::string::npos) << error.what();
  }
}

TEST_F(DaemonLockstep, EveryModelViewNeedsACamera) {
  prepare({.frames = 2});
  config_.cameras.pop_back();
  try {
    Daemon daemon(config_, options_);
    FAIL();
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("cameras.rear: missing"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace lsre::daemon
