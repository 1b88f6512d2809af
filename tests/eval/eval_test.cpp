// The evaluation's metrics on hand-made label sequences with known answers
// (accuracy, recall, false alarms, F1, event recall, lead time with flags
// before the onset, events never detected, clips without events), and the
// clip evaluator's refusals of clips the model cannot judge.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "lsre/eval/clip_evaluation.hpp"
#include "lsre/eval/metrics.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/sim/clip_writer.hpp"

using lsre::dataset::ClipEvent;
using lsre::eval::count_frames;
using lsre::eval::false_alarm_spread;
using lsre::eval::FalseAlarmSpread;
using lsre::eval::score_events;

namespace {

std::vector<bool> flags(const std::string& pattern) {
  std::vector<bool> out;
  for (const char c : pattern) out.push_back(c == '1');
  return out;
}

}  // namespace

TEST(FrameMetrics, CountAgainstTheTruth) {
  //                      truth: 0 0 0 0 1 1 1 1 0 0
  const auto counts = count_frames(flags("0000111100"), flags("0100110000"));
  EXPECT_EQ(counts.true_positives, 2);
  EXPECT_EQ(counts.false_negatives, 2);
  EXPECT_EQ(counts.false_positives, 1);
  EXPECT_EQ(counts.true_negatives, 5);
  EXPECT_DOUBLE_EQ(counts.accuracy(), 0.7);
  EXPECT_DOUBLE_EQ(counts.recall(), 0.5);
  EXPECT_DOUBLE_EQ(counts.false_alarm_rate(), 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(counts.precision(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(counts.f1(), 2.0 * (2.0 / 3.0) * 0.5 / (2.0 / 3.0 + 0.5));
  EXPECT_THROW((void)count_frames(flags("01"), flags("0")), std::invalid_argument);
}

TEST(FrameMetrics, AlwaysSafeHasNoRecallAndNoFalseAlarms) {
  auto counts = count_frames(flags("0011"), flags("0000"));
  EXPECT_DOUBLE_EQ(counts.accuracy(), 0.5);
  EXPECT_DOUBLE_EQ(counts.recall(), 0.0);
  EXPECT_DOUBLE_EQ(counts.false_alarm_rate(), 0.0);
  EXPECT_DOUBLE_EQ(counts.f1(), 0.0);
  counts += count_frames(flags("11"), flags("11"));
  EXPECT_EQ(counts.frames(), 6);
  EXPECT_DOUBLE_EQ(counts.recall(), 0.5);
}

// Which drives alarm and where along them: a drive flagged only in its last
// tenth shows in that tenth alone, and an unflagged drive counts as a drive.
TEST(FrameMetrics, FalseAlarmSpreadFindsTheDrivesAndTheTenths) {
  std::vector<bool> late(20), clean(20), early(40);
  late[18] = late[19] = true;  // the last tenth of 20 frames
  early[0] = true;             // the first tenth of 40 frames (frames 0-3)
  const FalseAlarmSpread spread = false_alarm_spread({late, clean, early});
  EXPECT_EQ(spread.drives, 3);
  EXPECT_EQ(spread.drives_alarmed, 2);
  EXPECT_DOUBLE_EQ(spread.worst_drive_rate, 0.1);
  // 2 + 2 + 4 frames in each tenth: the first holds 1 flag, the last 2.
  EXPECT_DOUBLE_EQ(spread.by_tenth[0], 1.0 / 8.0);
  EXPECT_DOUBLE_EQ(spread.by_tenth[9], 2.0 / 8.0);
  for (int part = 1; part < 9; ++part) EXPECT_EQ(spread.by_tenth[static_cast<std::size_t>(part)], 0.0) << part;
  EXPECT_EQ(false_alarm_spread({}).drives, 0);
}

TEST(EventMetrics, LeadTimeCountsFlagsBeforeTheOnsetWithinTheWindow) {
  // 10 Hz; the event runs from 1.0 s to 1.5 s (frames 10-14).
  const std::vector<ClipEvent> events = {{1.0, 1.5, "school_bus"}};
  // First flag at frame 7 (0.3 s early), held into the event.
  auto outcome = score_events(events, flags("0000000111111000"), 10.0, 0.5);
  ASSERT_EQ(outcome.size(), 1U);
  EXPECT_TRUE(outcome[0].detected);
  EXPECT_NEAR(*outcome[0].lead_s, 0.3, 1e-9);
  EXPECT_NEAR(*outcome[0].detection_s, 1.0, 1e-9);
  // A flag before the window does not count as lead; the run into the event does.
  outcome = score_events(events, flags("1100000001110000"), 10.0, 0.5);
  EXPECT_NEAR(*outcome[0].lead_s, 0.1, 1e-9);
  // A run that starts before the window counts from the window's start.
  outcome = score_events(events, flags("0011111111110000"), 10.0, 0.5);
  EXPECT_NEAR(*outcome[0].lead_s, 0.5, 1e-9);
  // A warning that stopped before the onset is no lead, even inside the window.
  outcome = score_events(events, flags("0000000110011000"), 10.0, 0.5);
  EXPECT_TRUE(outcome[0].detected);
  EXPECT_NEAR(*outcome[0].lead_s, -0.1, 1e-9);
  // Detected late: negative lead.
  outcome = score_events(events, flags("0000000000001100"), 10.0, 0.5);
  EXPECT_TRUE(outcome[0].detected);
  EXPECT_NEAR(*outcome[0].lead_s, -0.2, 1e-9);
}

TEST(EventMetrics, FlagsOnlyBeforeTheOnsetOrAfterTheEndDoNotDetect) {
  const std::vector<ClipEvent> events = {{1.0, 1.5, "school_bus"}};
  auto outcome = score_events(events, flags("0000000110000000"), 10.0, 0.5);
  EXPECT_FALSE(outcome[0].detected) << "a warning that ends before the onset";
  EXPECT_FALSE(outcome[0].lead_s.has_value());
  outcome = score_events(events, flags("0000000000000001"), 10.0, 0.5);
  EXPECT_FALSE(outcome[0].detected) << "frame 15 is the event's end, not in it";

  lsre::eval::EventSummary summary;
  summary.add(score_events(events, flags("0000000000110000"), 10.0, 0.5));  // lead 0.0
  summary.add(score_events(events, flags("0000000000000000"), 10.0, 0.5));  // never detected
  summary.add(score_events({}, flags("1111"), 10.0, 0.5));                  // a clip without events
  summary.add(score_events(events, flags("0000001111110000"), 10.0, 0.5));  // lead 0.4 (window 0.5)
  EXPECT_EQ(summary.events, 3);
  EXPECT_EQ(summary.detected, 2);
  EXPECT_NEAR(summary.recall(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(summary.mean_lead_s(), 0.2, 1e-9);
}

TEST(ClipEvaluator, RefusesClipsTheModelCannotJudge) {
  const lsre::models::Model model = lsre::models::load_model(LSRE_MODELS_DIR "/lsre-v1.safetensors");
  lsre::eval::ClipEvaluator evaluator(model, lsre::models::default_counterfactual_plans(), {},
                                      LSRE_CONFIG_DIR "/ego.dbc");
  const auto root = std::filesystem::temp_directory_path() / ("lsre-eval-test-" + std::to_string(::getpid()));
  lsre::sim::ClipOptions options;
  options.width = 32;
  options.height = 32;
  options.dbc_path = LSRE_CONFIG_DIR "/ego.dbc";
  const std::string clip = (root / "small").string();
  lsre::sim::write_clip({lsre::sim::Scenario::school_bus, lsre::sim::Variant::indist, 5, 2.0}, options, clip);
  try {
    (void)evaluator.evaluate(clip);
    FAIL() << "32x32 views for a 64x64 model";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("cam/front/000000.png: 32x32, the model takes 64x64"), std::string::npos)
        << error.what();
  }
  options.width = options.height = 64;
  options.horizontal_fov_deg = {90.0, 90.0, 90.0, 90.0};  // another rig than the model's
  lsre::sim::write_clip({lsre::sim::Scenario::school_bus, lsre::sim::Variant::indist, 5, 2.0}, options, clip);
  try {
    (void)evaluator.evaluate(clip);
    FAIL() << "a 90-degree rig for a model trained on another";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("meta.json: the front camera's field of view is 90.000000 degrees"),
              std::string::npos)
        << error.what();
  }
  options.horizontal_fov_deg = lsre::sim::kDefaultFieldsOfView;
  lsre::sim::write_clip({lsre::sim::Scenario::school_bus, lsre::sim::Variant::indist, 5, 2.0}, options, clip);
  const auto result = evaluator.evaluate(clip);
  EXPECT_EQ(result.truth.size(), 20U);
  EXPECT_EQ(result.shipped.value.size(), 20U);
  EXPECT_EQ(result.heuristic.size(), 20U);
  // The same clip twice gives the same trace: the Monitor is reset per clip.
  EXPECT_EQ(evaluator.evaluate(clip).shipped.value, result.shipped.value);
  // Labels without ground truth are refused with the file and frame.
  {
    std::ofstream labels(clip + "/labels.csv");
    labels << "frame,t_s,gt_unsafe,teacher_unsafe,teacher_conf,key_frame\n";
    for (int frame = 0; frame < 20; ++frame) labels << frame << "," << frame / 10.0 << ",,,,0\n";
  }
  try {
    (void)evaluator.evaluate(clip);
    FAIL() << "labels without gt_unsafe";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("labels.csv: frame 0 has no gt_unsafe"), std::string::npos)
        << error.what();
  }
  std::filesystem::remove_all(root);
}
