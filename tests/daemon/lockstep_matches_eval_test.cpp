// lsred's lockstep replay and `lsre eval` score the same thing: on a
// simulated school-bus clip with the committed model, every tick report of
// the real daemon (replay cameras, the CAN log through the DBC decoder, the
// tick) carries the margin, value, counterfactual values, risk state and
// early warning of the evaluation's trace for that frame, bit for bit. The
// evaluation decodes images and ego state on its own path (hal's
// read_rgb_image, dataset::read_clip_ego), so this holds only while both
// paths agree.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "lsre/daemon/daemon.hpp"
#include "lsre/daemon/daemon_config.hpp"
#include "lsre/daemon/fault_flags.hpp"
#include "lsre/daemon/monitor_tick.hpp"
#include "lsre/eval/clip_evaluation.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/models/monitor.hpp"
#include "lsre/sim/clip_writer.hpp"
#include "test_clip.hpp"

namespace lsre::daemon {
namespace {

constexpr const char* kModel = LSRE_MODELS_DIR "/lsre-v1.safetensors";

std::vector<TickReport> lockstep_tick_reports(const std::string& folder, const std::string& clip) {
  test::write_test_config(folder + "/lsred.toml", clip, kModel, "", test::test_dds_domain(100, 40));
  DaemonOptions options;
  options.lockstep = true;
  options.publish_dds = false;
  std::mutex mutex;
  std::vector<TickReport> reports;
  options.on_report = [&](const TickReport& report) {
    const std::lock_guard<std::mutex> lock(mutex);
    if ((report.faults & kFaultNotRunning) == 0) reports.push_back(report);  // not the start-up and stopping ones
  };
  Daemon daemon(load_daemon_config(folder + "/lsred.toml"), options);
  daemon.run_lockstep();
  const std::lock_guard<std::mutex> lock(mutex);
  return reports;
}

TEST(LockstepReplay, ReportsWhatLsreEvalScoresBitForBit) {
  const std::string folder = test::fresh_test_folder("lockstep_matches_eval");
  const std::string clip = folder + "/emergency_vehicle";
  sim::ClipOptions clip_options;
  clip_options.dbc_path = LSRE_CONFIG_DIR "/ego.dbc";
  // The paper preset's test clip emergency_vehicle_indist_0085 (docs/results.md's plot):
  // the model warns a second before the ambulance's onset and flags it after.
  sim::write_clip({sim::Scenario::emergency_vehicle, sim::Variant::indist, 86, 10.0}, clip_options, clip);

  const models::Model model = models::load_model(kModel);
  eval::ClipEvaluator evaluator(model, models::default_counterfactual_plans(), {}, LSRE_CONFIG_DIR "/ego.dbc", {});
  const eval::ClipResult evaluated = evaluator.evaluate(clip);
  const eval::MonitorTrace& trace = evaluated.shipped;
  const std::vector<TickReport> reports = lockstep_tick_reports(folder, clip);

  ASSERT_EQ(trace.margin.size(), 100U);
  ASSERT_EQ(reports.size(), trace.margin.size()) << "one tick per frame";
  int unsafe_ticks = 0;
  int warned_ticks = 0;
  for (std::size_t t = 0; t < reports.size(); ++t) {
    SCOPED_TRACE(t);
    const TickReport& report = reports[t];
    ASSERT_EQ(report.faults, 0U);
    ASSERT_EQ(trace.faults[t], 0U);
    EXPECT_EQ(std::memcmp(&report.margin, &trace.margin[t], sizeof(float)), 0)
        << report.margin << " vs " << trace.margin[t];
    EXPECT_EQ(std::memcmp(&report.value, &trace.value[t], sizeof(float)), 0)
        << report.value << " vs " << trace.value[t];
    ASSERT_GT(report.counterfactual_count, 0U);
    for (std::size_t plan = 0; plan < report.counterfactual_count; ++plan) {
      EXPECT_EQ(std::memcmp(&report.counterfactual_values[plan], &trace.counterfactual_values[t][plan], sizeof(float)),
                0);
    }
    EXPECT_EQ(report.state == models::RiskState::unsafe, static_cast<bool>(trace.flagged[t]));
    EXPECT_EQ(report.early_warning, static_cast<bool>(trace.warning[t]));
    unsafe_ticks += report.state == models::RiskState::unsafe ? 1 : 0;
    warned_ticks += report.early_warning ? 1 : 0;
  }
  // The comparison means something only if the clip exercises both outputs.
  EXPECT_GT(unsafe_ticks, 0) << "the model flags the ambulance";
  EXPECT_GT(warned_ticks, 0);
  std::filesystem::remove_all(folder);
}

}  // namespace
}  // namespace lsre::daemon
