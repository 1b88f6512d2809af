// The evaluation's metrics on hand-made label sequences with known answers
// (accuracy, recall, false alarms, F1, event recall, lead time with flags
// before the onset, events never detected, clips without events), and the
// clip evaluator's refusals of clips the model cannot judge, its trace against
// Monitor run directly on a clip, its heuristic baseline and its simulator
// branches; and the report's tables (I-IV, the ablations, the counterfactuals
// by category, the branch check) built from two hand-made clip traces, each
// figure against its value counted by hand.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "lsre/dataset/labels_csv.hpp"
#include "lsre/eval/clip_evaluation.hpp"
#include "lsre/eval/evaluation_shard.hpp"
#include "lsre/eval/evaluation_tally.hpp"
#include "lsre/eval/metrics.hpp"
#include "lsre/eval/report.hpp"
#include "lsre/hal/rgb_image.hpp"
#include "lsre/label/dataset_teacher.hpp"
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

std::vector<float> floats(std::initializer_list<float> values) { return values; }

/// A hand-made trace: a school bus clip (unsafe from 0.5 s) and a normal drive
/// whose first frame is a FAULT, 10 frames each at 10 fps. Every figure the
/// report test expects is counted by hand from these patterns.
std::vector<lsre::eval::ClipResult> hand_made_clips() {
  std::vector<lsre::eval::ClipResult> clips(2);
  lsre::eval::ClipResult& bus = clips[0];
  bus.meta.category = "school_bus";
  bus.meta.variant = "indist";
  bus.meta.frames = 10;
  bus.meta.events = {{0.5, 1.0, "school_bus"}};
  bus.truth = flags("0000011111");
  // The state band [-0.1, 0.1]: 0.05 at frame 5 is inside it, so the state turns at frame 6.
  bus.shipped.state_signal = floats({1, 1, 1, 1, 1, 0.05F, -0.5F, -0.5F, -0.5F, -0.5F});
  bus.shipped.margin = bus.shipped.state_signal;
  bus.shipped.flagged = flags("0000001111");
  // The warning band [-0.1, 0.1] on V_t: on at frames 3-5.
  bus.shipped.value = floats({1, 1, 1, -0.5F, -0.5F, -0.5F, 1, 1, 1, 1});
  bus.shipped.warning = flags("0001110000");
  bus.teacher_every_frame = flags("0000111111");
  bus.heuristic = flags("0000011111");
  bus.variant_values = {floats({1, 1, 1, 1, 1, 1, 1, 1, 1, 1})};  // a rollout variant that never warns

  lsre::eval::ClipResult& normal = clips[1];
  normal.meta.category = "normal";
  normal.meta.variant = "indist";
  normal.meta.frames = 10;
  normal.truth = flags("0000000000");
  // On the FAULT frame the signals say safe: only the fault bits can flag it.
  normal.shipped.state_signal = floats({1, 1, 1, 1, 1, 1, 1, -0.05F, -1, -1});
  normal.shipped.margin = normal.shipped.state_signal;
  normal.shipped.flagged = flags("1000000011");  // the FAULT, then the state's hysteresis from frame 8
  normal.shipped.value = floats({1, 1, 1, 1, 1, 1, 1, -0.5F, -0.5F, -0.5F});
  normal.shipped.warning = flags("1000000111");
  normal.teacher_every_frame = flags("0100000000");
  normal.heuristic = flags("0000000000");
  normal.variant_values = {floats({1, 1, 1, 1, 1, 1, 1, 1, 1, 1})};
  for (lsre::eval::ClipResult& clip : clips) {
    clip.shipped.faults.assign(10, 0U);
    clip.shipped.step_ns.assign(10, 2'000'000);
    // One plan: +0.5 on V_t where the truth is unsafe, -0.1 where it is safe.
    for (std::size_t t = 0; t < 10; ++t) {
      std::array<float, lsre::models::kMaxCounterfactualPlans> values{};
      values[0] = clip.shipped.value[t] + (clip.truth[t] ? 0.5F : -0.1F);
      clip.shipped.counterfactual_values.push_back(values);
    }
  }
  // The simulator's branches at frames 0 and 5, the held action then "brake":
  // on the bus clip the held action breaks the rule from both, braking only
  // from frame 5 (the bus already passed within range); on the normal drive nothing.
  bus.branches = {{0, 5}, {{true, false}, {true, true}}};
  normal.branches = {{0, 5}, {{false, false}, {false, false}}};
  normal.shipped.faults[0] = lsre::models::kFaultMissingView;
  normal.shipped.counterfactual_values[0][0] = 100.0F;  // a FAULT frame's values mean nothing
  normal.shipped.step_ns[0] = 0;
  return clips;
}

const nlohmann::json& row_where(const nlohmann::json& rows, const std::string& key, const std::string& value,
                                const std::string& key2 = "", const std::string& value2 = "",
                                const std::string& key3 = "", const std::string& value3 = "") {
  for (const nlohmann::json& row : rows) {
    if (row[key] == value && (key2.empty() || row[key2] == value2) && (key3.empty() || row[key3] == value3)) return row;
  }
  throw std::runtime_error("no row with " + key + " = " + value + " " + value2 + " " + value3);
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
                                      LSRE_CONFIG_DIR "/ego.dbc", {});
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

TEST(Report, TablesOfHandMadeTracesHoldTheHandCountedFigures) {
  lsre::models::ModelMetadata model;
  model.state_band = {-0.1F, 0.1F};
  model.warning_band = {-0.1F, 0.1F};
  model.state_window = 1;
  lsre::eval::ReportContext context;
  context.lead_window_s = 3.0;
  const nlohmann::json report = lsre::eval::build_report(hand_made_clips(), model, {{"brake", {-5.0F, std::nanf("")}}},
                                                         {{"K = 10", 10, 0.97F}}, context);

  // Header: 20 frames, one of them a FAULT.
  EXPECT_EQ(report["header"]["clips"], 2);
  EXPECT_EQ(report["header"]["frames"], 20);
  EXPECT_EQ(report["header"]["fault_frames"], 1);

  // Table I on the bus clip: the state 0000001111 against 0000011111 is 9 of 10
  // right, 4 of 5 unsafe found; the teacher 0000111111 9 of 10 and 5 of 5.
  const nlohmann::json& frames = report["frame_detection"];
  for (const std::string category : {"school_bus", "overall"}) {
    SCOPED_TRACE(category);
    const auto& lsre = row_where(frames, "category", category, "variant", "indist", "method", "LSRE");
    EXPECT_DOUBLE_EQ(lsre["accuracy"].get<double>(), 0.9);
    EXPECT_DOUBLE_EQ(lsre["recall"].get<double>(), 0.8);
    EXPECT_EQ(lsre["frames"], 10) << "the normal drive is not a scenario clip";
    const auto& teacher = row_where(frames, "category", category, "variant", "indist", "method", "VLM-Only");
    EXPECT_DOUBLE_EQ(teacher["accuracy"].get<double>(), 0.9);
    EXPECT_DOUBLE_EQ(teacher["recall"].get<double>(), 1.0);
    const auto& always_safe = row_where(frames, "category", category, "variant", "indist", "method", "Always-Safe");
    EXPECT_DOUBLE_EQ(always_safe["accuracy"].get<double>(), 0.5);
    EXPECT_DOUBLE_EQ(always_safe["recall"].get<double>(), 0.0);
    const auto& heuristic = row_where(frames, "category", category, "variant", "indist", "method", "Heuristic");
    EXPECT_DOUBLE_EQ(heuristic["accuracy"].get<double>(), 1.0);
  }
  EXPECT_EQ(row_where(frames, "category", "emergency_vehicle", "variant", "indist", "method", "LSRE")["frames"], 0);

  // Table II: LSRE's state or warning, 0001111111, detects at frame 5 and its
  // run starts at frame 3: 0.2 s early; the teacher's run starts at 4 (0.1 s),
  // the heuristic's at the onset.
  const nlohmann::json& events = report["event_warning"];
  const auto& lsre_events = row_where(events, "method", "LSRE");
  EXPECT_EQ(lsre_events["school_bus"]["events"], 1);
  EXPECT_DOUBLE_EQ(lsre_events["school_bus"]["recall"].get<double>(), 1.0);
  EXPECT_NEAR(lsre_events["school_bus"]["mean_lead_s"].get<double>(), 0.2, 1e-9);
  EXPECT_NEAR(lsre_events["overall"]["mean_lead_s"].get<double>(), 0.2, 1e-9);
  EXPECT_EQ(lsre_events["emergency_vehicle"]["events"], 0);
  EXPECT_NEAR(row_where(events, "method", "VLM-Only")["school_bus"]["mean_lead_s"].get<double>(), 0.1, 1e-9);
  EXPECT_NEAR(row_where(events, "method", "Heuristic")["school_bus"]["mean_lead_s"].get<double>(), 0.0, 1e-9);

  // Table III on the normal drive: the FAULT frame counts as flagged in every LSRE row.
  const nlohmann::json& alarms = report["false_alarms"]["rows"];
  EXPECT_DOUBLE_EQ(row_where(alarms, "method", "LSRE")["false_alarm_rate"].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(row_where(alarms, "method", "LSRE w/o filter")["false_alarm_rate"].get<double>(), 0.4)
      << "frame 7 (-0.05) is below the band's centre, inside the band";
  EXPECT_DOUBLE_EQ(row_where(alarms, "method", "LSRE warning")["false_alarm_rate"].get<double>(), 0.4);
  EXPECT_DOUBLE_EQ(row_where(alarms, "method", "LSRE warning w/o filter")["false_alarm_rate"].get<double>(), 0.4);
  EXPECT_DOUBLE_EQ(row_where(alarms, "method", "VLM-Only")["false_alarm_rate"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(row_where(alarms, "method", "Heuristic")["false_alarm_rate"].get<double>(), 0.0);
  EXPECT_EQ(row_where(alarms, "method", "LSRE")["drives_alarmed"], 1);
  EXPECT_DOUBLE_EQ(row_where(alarms, "method", "LSRE")["worst_drive_rate"].get<double>(), 0.3);
  EXPECT_NEAR(report["false_alarms"]["minutes"].get<double>(), 1.0 / 60.0, 1e-12);

  // Latency over every step: nineteen of 2 ms and one of 0.
  EXPECT_EQ(report["latency"]["steps"], 20);
  EXPECT_DOUBLE_EQ(report["latency"]["median_ms"].get<double>(), 2.0);

  // Ablations: each signal alone. The state's g_t detects at frame 6 (0.1 s
  // late), V_t through its band flags 0001110000 (4 of 10 right, 1 of 5
  // unsafe, events 0.2 s early), the variant never warns (nothing detected).
  const nlohmann::json& ablations = report["ablations"];
  ASSERT_EQ(ablations.size(), 5U) << "state and V_t, with and without the filter, and one variant";
  const auto& state = ablations[0];
  EXPECT_EQ(state["name"], "g_t over 1 ticks (state)");
  EXPECT_TRUE(state["hysteresis"].get<bool>());
  EXPECT_DOUBLE_EQ(state["accuracy"].get<double>(), 0.9);
  EXPECT_DOUBLE_EQ(state["recall"].get<double>(), 0.8);
  EXPECT_DOUBLE_EQ(state["normal_false_alarm_rate"].get<double>(), 0.3);
  EXPECT_NEAR(state["mean_lead_s"].get<double>(), -0.1, 1e-9);
  const auto& value = ablations[1];
  EXPECT_EQ(value["name"], "V_t, K = 50, gamma = 0.97 (warning)");
  EXPECT_DOUBLE_EQ(value["accuracy"].get<double>(), 0.4);
  EXPECT_DOUBLE_EQ(value["recall"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(value["normal_false_alarm_rate"].get<double>(), 0.4);
  EXPECT_NEAR(value["mean_lead_s"].get<double>(), 0.2, 1e-9);
  EXPECT_FALSE(ablations[2]["hysteresis"].get<bool>());
  EXPECT_DOUBLE_EQ(ablations[2]["normal_false_alarm_rate"].get<double>(), 0.4) << "without the filter";
  const auto& variant = ablations[4];
  EXPECT_EQ(variant["name"], "V_t, K = 10");
  EXPECT_DOUBLE_EQ(variant["accuracy"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(variant["event_recall"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(variant["normal_false_alarm_rate"].get<double>(), 0.1) << "its FAULT frame only";

  // Counterfactuals: +0.5 on the 5 unsafe frames, -0.1 on the 14 safe frames
  // that are not FAULT.
  const nlohmann::json& plan = row_where(report["counterfactuals"], "plan", "brake", "category", "overall");
  EXPECT_NEAR(plan["mean_change_unsafe"].get<double>(), 0.5, 1e-6);
  EXPECT_NEAR(plan["mean_change_safe"].get<double>(), -0.1, 1e-6);
  EXPECT_DOUBLE_EQ(plan["raised_on_unsafe"].get<double>(), 1.0);
  EXPECT_EQ(plan["unsafe_frames"], 5);
  EXPECT_EQ(plan["safe_frames"], 14);
  // By category: the bus clip's 5 unsafe and 5 safe frames; the normal drive's 9 safe ones.
  const nlohmann::json& on_bus = row_where(report["counterfactuals"], "plan", "brake", "category", "school_bus");
  EXPECT_EQ(on_bus["unsafe_frames"], 5);
  EXPECT_EQ(on_bus["safe_frames"], 5);
  const nlohmann::json& on_normal = row_where(report["counterfactuals"], "plan", "brake", "category", "normal");
  EXPECT_EQ(on_normal["unsafe_frames"], 0);
  EXPECT_EQ(on_normal["safe_frames"], 9);
  EXPECT_NEAR(on_normal["mean_change_safe"].get<double>(), -0.1, 1e-6);
  EXPECT_EQ(row_where(report["counterfactuals"], "plan", "brake", "category", "emergency_vehicle")["safe_frames"], 0);

  // The noise: the held V's tick-to-tick change on safe frames with no FAULT.
  // Bus: frames 0-4 (1, 1, 1, -0.5, -0.5): 1.5 over 4 ticks; normal: frames
  // 1-9 (frame 0 a FAULT): 1.5 over 8 ticks.
  const nlohmann::json& noise = report["value_noise"];
  EXPECT_DOUBLE_EQ(row_where(noise, "category", "school_bus")["mean_tick_change"].get<double>(), 1.5 / 4);
  EXPECT_EQ(row_where(noise, "category", "normal")["ticks"], 8);
  EXPECT_DOUBLE_EQ(row_where(noise, "category", "normal")["mean_tick_change"].get<double>(), 1.5 / 8);
  EXPECT_DOUBLE_EQ(row_where(noise, "category", "overall")["mean_tick_change"].get<double>(), 3.0 / 12);

  // The branch check, V below the warning band's centre (0) against the
  // branches. Bus, held action: V 1 at frame 0 (the rule will break: wrong),
  // -0.5 at frame 5 (right); brake: V 0.9 at frame 0 (not broken: right),
  // 0.0 at frame 5 (broken: wrong). Normal drive: frame 0 is a FAULT and left
  // out; at frame 5 V 1 and 0.9, nothing broken: right twice.
  const nlohmann::json& checks = report["branch_checks"];
  const nlohmann::json& held_bus = row_where(checks, "plan", "held action", "category", "school_bus");
  EXPECT_EQ(held_bus["pairs"], 2);
  EXPECT_DOUBLE_EQ(held_bus["agreement"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(held_bus["broken_share"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(held_bus["warned_share"].get<double>(), 0.5);
  const nlohmann::json& brake_bus = row_where(checks, "plan", "brake", "category", "school_bus");
  EXPECT_DOUBLE_EQ(brake_bus["agreement"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(brake_bus["broken_share"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(brake_bus["warned_share"].get<double>(), 0.0);
  EXPECT_EQ(row_where(checks, "plan", "held action", "category", "normal")["pairs"], 1);
  const nlohmann::json& held_all = row_where(checks, "plan", "held action", "category", "overall");
  EXPECT_EQ(held_all["pairs"], 3);
  EXPECT_DOUBLE_EQ(held_all["agreement"].get<double>(), 2.0 / 3.0);
}

// ClipEvaluator's trace is Monitor's, run directly on the clip's images and
// ego state, bit for bit; each rollout variant is a Monitor with its K and
// gamma; the truth is labels.csv's gt_unsafe; the heuristic, blind to
// compliance, flags every unsafe frame of a school-bus clip.
TEST(ClipEvaluator, ItsTraceIsMonitorOnTheClipAndItsBaselinesFollowTheirRules) {
  const lsre::models::Model model = lsre::models::load_model(LSRE_MODELS_DIR "/lsre-v1.safetensors");
  const lsre::eval::RolloutVariant variant{"K = 10, gamma = 0.90", 10, 0.9F};
  lsre::eval::ClipEvaluator evaluator(model, lsre::models::default_counterfactual_plans(), {variant},
                                      LSRE_CONFIG_DIR "/ego.dbc", {});
  const auto root = std::filesystem::temp_directory_path() / ("lsre-eval-trace-" + std::to_string(::getpid()));
  lsre::sim::ClipOptions options;
  options.dbc_path = LSRE_CONFIG_DIR "/ego.dbc";
  const std::string clip = (root / "bus").string();
  lsre::sim::write_clip({lsre::sim::Scenario::school_bus, lsre::sim::Variant::indist, 5, 8.0}, options, clip);
  const lsre::eval::ClipResult result = evaluator.evaluate(clip);
  ASSERT_EQ(result.meta.frames, 80);
  ASSERT_EQ(result.shipped.margin.size(), 80U);

  lsre::models::Monitor shipped(model);
  lsre::models::Model variant_model = model;
  variant_model.metadata.horizon = 10;
  variant_model.metadata.gamma = 0.9F;
  lsre::models::MonitorConfig no_plans;
  no_plans.counterfactual_plans.clear();  // a variant rolls out the held action alone
  lsre::models::Monitor variant_monitor(variant_model, no_plans);
  const std::vector<lsre::dataset::EgoSample> ego =
      lsre::dataset::read_clip_ego(result.meta, LSRE_CONFIG_DIR "/ego.dbc");
  const std::vector<lsre::dataset::FrameLabel> labels = lsre::dataset::read_labels_csv(clip + "/labels.csv");
  int unsafe_frames = 0;
  for (int frame = 0; frame < 80; ++frame) {
    SCOPED_TRACE(frame);
    std::vector<lsre::hal::RgbImage> images;
    std::vector<const std::uint8_t*> views;
    for (const std::string& view : result.meta.views) {
      images.push_back(lsre::hal::read_rgb_image(lsre::dataset::view_image_path(clip, view, frame)));
    }
    for (const lsre::hal::RgbImage& image : images) views.push_back(image.pixels.data());
    const auto& sample = ego[static_cast<std::size_t>(frame)];
    const lsre::models::Observation observation{views, sample.ego, sample.action, {}, 0};
    const lsre::models::RiskReport expected = shipped.step(observation);
    const auto t = static_cast<std::size_t>(frame);
    EXPECT_EQ(std::memcmp(&result.shipped.margin[t], &expected.margin, sizeof(float)), 0);
    EXPECT_EQ(std::memcmp(&result.shipped.value[t], &expected.value, sizeof(float)), 0);
    EXPECT_EQ(result.shipped.state_signal[t], expected.state_signal);
    EXPECT_EQ(result.shipped.flagged[t], expected.unsafe);
    EXPECT_EQ(result.shipped.warning[t], expected.warning);
    EXPECT_EQ(result.shipped.faults[t], 0U);
    EXPECT_EQ(result.shipped.counterfactual_values[t][0], expected.counterfactual_values[0]);
    const float variant_value = variant_monitor.step(observation).value;
    EXPECT_EQ(std::memcmp(&result.variant_values[0][t], &variant_value, sizeof(float)), 0);
    ASSERT_TRUE(labels[t].gt_unsafe.has_value());
    EXPECT_EQ(result.truth[t], *labels[t].gt_unsafe);
    if (result.truth[t]) {
      ++unsafe_frames;
      EXPECT_TRUE(result.heuristic[t]) << "moving toward a stopped bus within 40 m: the heuristic flags it";
    }
  }
  EXPECT_GT(unsafe_frames, 5) << "the clip needs its event";
  // The clip's world branched at every tenth frame with the held action and
  // each plan: where the rule is broken at the branch itself, every plan's branch is.
  ASSERT_EQ(result.branches.frames.size(), 8U);
  ASSERT_EQ(result.branches.broken.size(), 8U);
  int broken_at_branch = 0;
  for (std::size_t b = 0; b < 8; ++b) {
    EXPECT_EQ(result.branches.frames[b], static_cast<int>(10 * b));
    ASSERT_EQ(result.branches.broken[b].size(), 1 + lsre::models::default_counterfactual_plans().size());
    if (!result.truth[10 * b]) continue;
    ++broken_at_branch;
    for (const bool broken : result.branches.broken[b]) EXPECT_TRUE(broken) << "branch at frame " << 10 * b;
  }
  EXPECT_GT(broken_at_branch, 0);
  ASSERT_EQ(result.teacher_every_frame.size(), 80U);
  std::filesystem::remove_all(root);
}

// VLM-Only is the teacher that labelled the dataset, asked on every frame: a
// clip labelled by `lsre label` on every frame with another teacher seed gets
// the labeller's answer on each frame; the default teacher, or a key frame
// edited by hand, is refused naming labels.csv and the frame.
TEST(ClipEvaluator, VlmOnlyIsTheTeacherThatLabelledTheDataset) {
  const lsre::models::Model model = lsre::models::load_model(LSRE_MODELS_DIR "/lsre-v1.safetensors");
  const auto root = std::filesystem::temp_directory_path() / ("lsre-eval-teacher-" + std::to_string(::getpid()));
  lsre::sim::ClipOptions options;
  options.dbc_path = LSRE_CONFIG_DIR "/ego.dbc";
  const std::string clip = (root / "bus").string();
  lsre::sim::write_clip({lsre::sim::Scenario::school_bus, lsre::sim::Variant::indist, 5, 8.0}, options, clip);
  const std::string label_command =
      std::string(LSRE_LSRE) + " label --dataset " + root.string() + " --every 1 --teacher-seed 11 > /dev/null";
  ASSERT_EQ(std::system(label_command.c_str()), 0) << label_command;

  const lsre::label::DatasetTeacher teacher = lsre::label::read_dataset_teacher(root.string());
  ASSERT_EQ(teacher.teacher, "sim");
  EXPECT_EQ(teacher.every, 1);
  ASSERT_TRUE(teacher.errors.has_value());
  EXPECT_EQ(teacher.errors->seed, 11U);
  const lsre::eval::TeacherBaseline labeller{*teacher.errors, true};
  const std::vector<lsre::dataset::FrameLabel> labels = lsre::dataset::read_labels_csv(clip + "/labels.csv");
  const lsre::eval::ClipResult result =
      lsre::eval::ClipEvaluator(model, {}, {}, LSRE_CONFIG_DIR "/ego.dbc", labeller).evaluate(clip);
  ASSERT_EQ(result.teacher_every_frame.size(), labels.size());
  int teacher_errors = 0;
  for (std::size_t t = 0; t < labels.size(); ++t) {
    ASSERT_TRUE(labels[t].key_frame && labels[t].teacher_unsafe.has_value()) << t;
    EXPECT_EQ(result.teacher_every_frame[t], *labels[t].teacher_unsafe) << "frame " << t;
    teacher_errors += result.teacher_every_frame[t] != result.truth[t] ? 1 : 0;
  }
  EXPECT_GT(teacher_errors, 0) << "the teacher errs somewhere on this clip, so agreeing with it means something";

  const lsre::eval::ClipResult by_default =
      lsre::eval::ClipEvaluator(model, {}, {}, LSRE_CONFIG_DIR "/ego.dbc", {}).evaluate(clip);
  ASSERT_NE(by_default.teacher_every_frame, result.teacher_every_frame)
      << "the default teacher (seed 7) answers otherwise on this clip";
  const auto refusal = [&](const lsre::eval::TeacherBaseline& baseline) {
    try {
      (void)lsre::eval::ClipEvaluator(model, {}, {}, LSRE_CONFIG_DIR "/ego.dbc", baseline).evaluate(clip);
    } catch (const std::runtime_error& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(refusal({lsre::label::EmulatedTeacherErrors{}, true}).find(clip + "/labels.csv: key frame "),
            std::string::npos);

  std::vector<lsre::dataset::FrameLabel> edited = labels;
  edited[3].teacher_unsafe = !*edited[3].teacher_unsafe;
  lsre::dataset::write_labels_csv(clip + "/labels.csv", edited);
  const std::string message = refusal(labeller);
  EXPECT_NE(message.find(clip + "/labels.csv: key frame 3 has teacher_unsafe"), std::string::npos) << message;
  std::filesystem::remove_all(root);
}

// The report is built from counts that add up: the hand-made clips tallied
// apart and added give the report of the two tallied together, and a
// tally.json read back gives it too. Merging shards checks they are the
// shards of one evaluation, each once.
TEST(EvaluationTally, ShardsAddUpToTheReportOfAllTheirClipsAndAMergeChecksThem) {
  lsre::models::ModelMetadata model;
  model.state_band = {-0.1F, 0.1F};
  model.warning_band = {-0.1F, 0.1F};
  const lsre::eval::TallySettings settings{model, {{"brake", {-5.0F, std::nanf("")}}}, {{"K = 10", 10, 0.97F}}, 3.0};
  const std::vector<lsre::eval::ClipResult> clips = hand_made_clips();
  const lsre::eval::ReportContext context;
  const nlohmann::json whole = lsre::eval::build_report(clips, model, settings.plans, settings.variants, context);

  std::vector<lsre::eval::EvaluationShard> shards(2);
  for (std::size_t i = 0; i < 2; ++i) {
    shards[i].shard = {static_cast<int>(1 - i), 2};  // given in the other order
    shards[i].model_sha256 = "abc";
    shards[i].tally = lsre::eval::empty_tally(settings);
    lsre::eval::add_clip(shards[i].tally, clips[i], settings);
    shards[i].plots.push_back({clips[i].meta.category + "/indist", static_cast<long>(10 - i), "traces/a.csv", {}});
    // The shard's tally.json, read back.
    shards[i] = lsre::eval::shard_from_json(lsre::eval::shard_to_json(shards[i]), "tally.json");
  }
  const lsre::eval::EvaluationShard merged = lsre::eval::merge_shards(shards);
  EXPECT_EQ(lsre::eval::build_report(merged.tally, model, context), whole);
  EXPECT_EQ(merged.shard.count, 1);
  ASSERT_EQ(merged.plots.size(), 2U);

  const auto refusal = [](const std::vector<lsre::eval::EvaluationShard>& given) {
    try {
      (void)lsre::eval::merge_shards(given);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(refusal({shards[0]}), "shard 0/2 is missing: give its folder too, or run it first (lsre eval --shard 0/2)");
  EXPECT_EQ(refusal({shards[0], shards[0], shards[1]}), "shard 1/2 is given twice: give each shard's folder once");
  lsre::eval::EvaluationShard other_model = shards[1];
  other_model.model_sha256 = "def";
  EXPECT_EQ(refusal({shards[0], other_model}), "shard 0/2 ran with model_sha256 def, shard 1/2 with abc");
  lsre::eval::EvaluationShard other_count = shards[1];
  other_count.shard = {0, 3};
  EXPECT_EQ(refusal({shards[0], other_count}), "shard 0/3 is one of 3, shard 1/2 one of 2");

  nlohmann::json broken = lsre::eval::shard_to_json(shards[0]);
  broken["tally"]["frame_detection"]["school_bus/indist/LSRE"] = {1, -2, 3, 4};
  try {
    (void)lsre::eval::shard_from_json(broken, "s/tally.json");
    FAIL() << "a negative count was read";
  } catch (const std::runtime_error& error) {
    EXPECT_EQ(std::string(error.what()),
              "s/tally.json: tally: frame_detection.school_bus/indist/LSRE: expected four counts [tp, fp, tn, fn]");
  }
}
