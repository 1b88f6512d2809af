// RecordingTriggers on scripted reports: each trigger fires on the tick its
// condition starts (a change) or has lasted its time (a held condition),
// once per run of the condition; a FAULT's NaN margin ends the runs of g.
#include "lsre/daemon/recording_triggers.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

namespace lsre::daemon {
namespace {

using models::RiskState;

TickReport report(RiskState state, float margin, float value) {
  TickReport r;
  r.state = state;
  r.margin = margin;
  r.value = value;
  return r;
}

const TickReport kSafe = report(RiskState::safe, 1.0F, 1.0F);

/// The ticks (0-based) on which any of `bits` fired.
std::vector<int> fired_at(RecordingTriggers& triggers, const std::vector<TickReport>& reports, std::uint32_t bits,
                          const std::vector<int>& external_at = {}) {
  std::vector<int> ticks;
  for (int i = 0; i < static_cast<int>(reports.size()); ++i) {
    const bool external = std::find(external_at.begin(), external_at.end(), i) != external_at.end();
    if ((triggers.on_report(reports[static_cast<std::size_t>(i)], external) & bits) != 0) ticks.push_back(i);
  }
  return ticks;
}

TEST(RecordingTriggers, UnsafeAndFaultFireOnTheChangeOnly) {
  RecordingTriggers triggers({});
  const TickReport unsafe = report(RiskState::unsafe, -1.0F, -1.0F);
  const TickReport fault =
      report(RiskState::fault, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::quiet_NaN());
  const std::vector<TickReport> reports = {kSafe, unsafe, unsafe, kSafe, unsafe, fault, fault, unsafe};
  RecordingTriggers for_fault({});
  EXPECT_EQ(fired_at(triggers, reports, kTriggerUnsafe), (std::vector<int>{1, 4, 7}));
  EXPECT_EQ(fired_at(for_fault, reports, kTriggerFault), (std::vector<int>{5}));
}

TEST(RecordingTriggers, TurnedOffTriggersNeverFire) {
  RecordingTriggerConfig config;
  config.on_unsafe = false;
  config.on_fault = false;
  config.caution_ticks = 0;
  config.disagreement_ticks = 0;
  config.near_zero_ticks = 0;
  RecordingTriggers triggers(config);
  std::vector<TickReport> reports(100, report(RiskState::caution, 0.0F, -1.0F));
  reports[10] = report(RiskState::unsafe, -1.0F, -1.0F);
  reports[20] = report(RiskState::fault, 0.0F, 0.0F);
  EXPECT_TRUE(fired_at(triggers, reports, ~0U).empty());
  EXPECT_EQ(fired_at(triggers, {kSafe, kSafe}, ~0U, {1}), (std::vector<int>{1})) << "an external request always counts";
}

TEST(RecordingTriggers, HeldConditionsFireOnceWhenTheyHaveLastedTheirTime) {
  RecordingTriggerConfig config;
  config.caution_ticks = 3;
  config.disagreement_ticks = 2;
  config.near_zero_margin = 0.1F;
  config.near_zero_ticks = 4;
  const TickReport caution = report(RiskState::caution, 0.5F, 0.5F);
  const TickReport disagree = report(RiskState::safe, 0.5F, -0.5F);
  const TickReport near_zero = report(RiskState::safe, 0.05F, 0.05F);
  {
    RecordingTriggers triggers(config);
    // Two ticks of CAUTION are not enough; then five: fires on the third, once.
    const std::vector<TickReport> reports = {caution, caution, kSafe, caution, caution, caution, caution, caution};
    EXPECT_EQ(fired_at(triggers, reports, kTriggerLongCaution), (std::vector<int>{5}));
  }
  {
    RecordingTriggers triggers(config);
    const std::vector<TickReport> reports = {disagree, kSafe, disagree, disagree, disagree, kSafe, disagree, disagree};
    EXPECT_EQ(fired_at(triggers, reports, kTriggerDisagreement), (std::vector<int>{3, 7}));
  }
  {
    RecordingTriggers triggers(config);
    std::vector<TickReport> reports(10, near_zero);
    reports[2] = report(RiskState::safe, -0.2F, 0.05F);  // |g| beyond the margin ends the run
    EXPECT_EQ(fired_at(triggers, reports, kTriggerMarginNearZero), (std::vector<int>{6}));
  }
}

TEST(RecordingTriggers, AFaultsNanEndsTheRunsOfTheMargin) {
  RecordingTriggerConfig config;
  config.disagreement_ticks = 3;
  config.near_zero_ticks = 3;
  RecordingTriggers triggers(config);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const TickReport disagree = report(RiskState::safe, 0.01F, -0.5F);
  const TickReport fault = report(RiskState::fault, nan, nan);
  const std::vector<TickReport> reports = {disagree, disagree, fault, disagree, disagree, disagree};
  EXPECT_EQ(fired_at(triggers, reports, kTriggerDisagreement | kTriggerMarginNearZero), (std::vector<int>{5}));
}

TEST(RecordingTriggers, NamesListTheBitsSet) {
  EXPECT_EQ(recording_trigger_names(kTriggerUnsafe | kTriggerExternal), "unsafe,external");
  EXPECT_EQ(recording_trigger_names(kTriggerLongCaution), "long_caution");
  EXPECT_EQ(recording_trigger_names(0), "");
}

}  // namespace
}  // namespace lsre::daemon
