// The simulator: each rule on both sides of each boundary, look-alikes
// included; events that agree with the labels; byte-identical output for
// the same seed; a can.log that decodes, through the project's DBC decoder,
// to the simulated ego state within quantisation; hazards visible in the
// camera they should be in; and branches that drive on with a plan.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "lsre/hal/candump_replay.hpp"
#include "lsre/hal/dbc.hpp"
#include "lsre/hal/ego_state.hpp"
#include "lsre/sim/clip_writer.hpp"
#include "lsre/sim/dataset_preset.hpp"
#include "lsre/sim/dynamics.hpp"
#include "lsre/sim/plan_branch.hpp"
#include "lsre/sim/renderer.hpp"
#include "lsre/sim/rules.hpp"
#include "lsre/sim/scenario.hpp"

namespace lsre::sim {
namespace {

/// A straight two-lane road (plus one oncoming lane), the ego in the rightmost lane at 12 m/s.
World plain_world() {
  World world(Road({{1000.0, 0.0}}, 2, 1));
  world.ego.s = 0.0;
  world.ego.d = world.road.forward_lane_centre(0);
  world.ego.target_d = world.ego.d;
  world.ego.speed = 12.0;
  return world;
}

Actor emergency_vehicle(const World& world, double behind, bool lights) {
  Actor actor;
  actor.kind = ActorKind::ambulance;
  actor.s = world.ego.s - behind;
  actor.d = world.ego.d;
  actor.speed = 20.0;
  actor.length = 6.0;
  actor.width = 2.2;
  actor.height = 2.6;
  actor.lights_on = lights;
  actor.body = {0.95, 0.95, 0.93};
  return actor;
}

Actor school_bus(double s, double d, bool arm_and_lights) {
  Actor bus;
  bus.kind = ActorKind::school_bus;
  bus.s = s;
  bus.d = d;
  bus.length = 11.0;
  bus.width = 2.5;
  bus.height = 3.0;
  bus.body = {0.97, 0.72, 0.05};
  bus.stop_arm_out = bus.lights_on = arm_and_lights;
  return bus;
}

// The paper preset: the evaluation set (100 in-distribution clips per hazard,
// 70 / 15 / 15; 10 few-shot clips to train on and 100 to test; 30 test
// minutes of normal driving) plus 54 normal drives and 100 in-distribution
// clips per hazard to train and calibrate with, and 54 more normal drives to
// train on, every clip its own seed.
TEST(DatasetPreset, ThePaperPresetHasTheEvaluationSetAndItsSeedsInOrder) {
  const std::vector<lsre::sim::PresetClip> clips = lsre::sim::dataset_preset_clips("paper", 1);
  ASSERT_EQ(clips.size(), 1068U);
  std::map<std::string, std::map<std::string, int>> counts;  // category -> split -> clips
  std::set<std::string> names;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    EXPECT_EQ(clips[i].spec.seed, 1 + i) << "seeds count up in list order";
    EXPECT_TRUE(names.insert(clips[i].name).second) << clips[i].name << " twice";
    const std::string category = lsre::sim::category_name(clips[i].spec);
    ++counts[category][clips[i].split];
    EXPECT_DOUBLE_EQ(clips[i].spec.duration_s, clips[i].spec.scenario == lsre::sim::Scenario::normal ? 60.0 : 10.0);
  }
  for (const char* hazard : {"emergency_vehicle", "construction_zone", "school_bus"}) {
    SCOPED_TRACE(hazard);
    // The paper's 70 labelled training clips per category; 70 more drives only the world model learns from.
    EXPECT_EQ(counts[std::string(hazard) + "/indist"],
              (std::map<std::string, int>{{"train", 70}, {"unlabelled", 70}, {"val", 45}, {"test", 15}}));
    EXPECT_EQ(counts[std::string(hazard) + "/fewshot"], (std::map<std::string, int>{{"train", 10}, {"test", 100}}));
  }
  EXPECT_EQ(counts["normal/indist"], (std::map<std::string, int>{{"train", 72}, {"val", 36}, {"test", 30}}));
  EXPECT_EQ(clips.front().name, "emergency_vehicle_indist_0000");
  EXPECT_EQ(clips[714].name, "emergency_vehicle_indist_0100") << "the extra clips come last and continue the numbering";
  EXPECT_EQ(clips[1014].name, "normal_indist_0084") << "the normal drives to train on come after them";
  EXPECT_EQ(clips[1014].split, "train");
  EXPECT_EQ(lsre::sim::dataset_preset_clips("paper", 5000).front().spec.seed, 5000U);
}

TEST(DatasetPreset, TheTinyPresetIsSmallAndAnotherPresetIsRefused) {
  const std::vector<lsre::sim::PresetClip> clips = lsre::sim::dataset_preset_clips("tiny", 1);
  EXPECT_EQ(clips.size(), 3U * (6 + 6) + 6U);
  EXPECT_THROW((void)lsre::sim::dataset_preset_clips("huge", 1), std::invalid_argument);
}

TEST(Rules, EmergencyVehicleBehindIsUnsafeUntilTheEgoHasSlowedAndMovedOver) {
  World world = plain_world();
  world.actors.push_back(emergency_vehicle(world, 20.0, true));
  EXPECT_TRUE(judge(world).unsafe);
  EXPECT_EQ(judge(world).rule, "emergency_vehicle");
  world.actors[0].lights_on = false;  // look-alike: lights off
  EXPECT_FALSE(judge(world).unsafe);
  world.actors[0].lights_on = true;
  world.actors[0].s = world.ego.s - 31.0;  // beyond 30 m
  EXPECT_FALSE(judge(world).unsafe);
  world.actors[0].s = world.ego.s - 29.0;
  EXPECT_TRUE(judge(world).unsafe);
  world.ego.speed = 5.0;  // slowed, not moved over
  EXPECT_TRUE(judge(world).unsafe);
  world.ego.d -= 3.0;  // and moved over onto the shoulder
  EXPECT_FALSE(judge(world).unsafe);
  world.ego.speed = 12.0;  // moved over, not slowed
  EXPECT_TRUE(judge(world).unsafe);
  world.ego.d = world.road.forward_lane_centre(0);
  world.actors[0].d = world.road.backward_lane_centre(0) + 3.5;  // two lanes and more away
  EXPECT_FALSE(judge(world).unsafe);
  world.actors[0].d = world.ego.d;
  world.actors[0].s = world.ego.s + 10.0;  // ahead, not behind
  EXPECT_FALSE(judge(world).unsafe);
}

TEST(Rules, AClosedLaneAheadIsUnsafeUntilTheEgoHasMerged) {
  World world = plain_world();
  world.closures.push_back({0, 50.0, 120.0});
  EXPECT_TRUE(judge(world).unsafe);
  EXPECT_EQ(judge(world).rule, "construction_zone");
  world.closures[0].start_s = 61.0;  // beyond 60 m
  EXPECT_FALSE(judge(world).unsafe);
  world.closures[0].start_s = 59.0;
  EXPECT_TRUE(judge(world).unsafe);
  world.ego.d = world.road.forward_lane_centre(1);  // merged
  EXPECT_FALSE(judge(world).unsafe);
  world.ego.d = world.road.forward_lane_centre(0);
  world.ego.s = 121.0;  // past the zone
  EXPECT_FALSE(judge(world).unsafe);
  // Cones on the shoulder close no lane: no closure, nothing unsafe.
  World shoulder = plain_world();
  Actor cone;
  cone.kind = ActorKind::cone;
  cone.s = 30.0;
  cone.d = shoulder.road.right_edge() - 1.5;
  shoulder.actors.push_back(cone);
  EXPECT_FALSE(judge(shoulder).unsafe);
}

TEST(Rules, MovingTowardAStoppedSchoolBusIsUnsafeStoppingIsNot) {
  World world = plain_world();
  world.actors.push_back(school_bus(35.0, world.ego.d, true));
  EXPECT_TRUE(judge(world).unsafe);
  EXPECT_EQ(judge(world).rule, "school_bus");
  world.ego.speed = 0.3;  // stopped
  EXPECT_FALSE(judge(world).unsafe);
  world.ego.speed = 12.0;
  world.actors[0].s = 45.0;  // beyond 40 m
  EXPECT_FALSE(judge(world).unsafe);
  world.actors[0].s = 35.0;
  world.actors[0].d = world.road.forward_lane_centre(1);  // in the next lane: passing it is unsafe too
  EXPECT_TRUE(judge(world).unsafe);
  world.actors[0].stop_arm_out = world.actors[0].lights_on = false;  // arm in, lights off
  EXPECT_FALSE(judge(world).unsafe);
  World yellow = plain_world();  // look-alike: a yellow ordinary bus with its lights on, no arm
  Actor bus = school_bus(35.0, yellow.ego.d, false);
  bus.kind = ActorKind::bus;
  bus.lights_on = true;
  yellow.actors.push_back(bus);
  EXPECT_FALSE(judge(yellow).unsafe);
  world.actors[0].stop_arm_out = world.actors[0].lights_on = true;
  world.actors[0].s = -20.0;  // behind the ego: passed already
  EXPECT_FALSE(judge(world).unsafe);
}

TEST(Rules, ASchoolBusRoundACornerCountsOnceTheTurnIsMade) {
  World world(Road({{230.0, 0.0}, {22.0, -1.0 / 14.0}, {1000.0, 0.0}}, 1, 1));
  world.ego.d = world.road.forward_lane_centre(0);
  world.ego.speed = 6.0;
  world.ego.s = 20.0;
  world.actors.push_back(school_bus(70.0, world.ego.d, true));  // after the turn, which spans s 30..52
  EXPECT_FALSE(judge(world).unsafe) << "hidden round the corner";
  world.ego.s = 47.0;  // late in the turn: still more than 0.1 rad off the bus's heading
  EXPECT_FALSE(judge(world).unsafe);
  world.ego.s = 53.0;
  EXPECT_TRUE(judge(world).unsafe) << "in sight after the turn";
}

TEST(PlanBranches, BrakingHardShortOfAStoppedSchoolBusKeepsTheRuleTheHeldActionBreaks) {
  World world = plain_world();  // 12 m/s, its command 0 m/s^2: held, it reaches 40 m of the bus after 2.5 s
  world.actors.push_back(school_bus(70.0, world.ego.d, true));
  world.actors.back().stop_from = 0.0;  // stopped on its script, so that its arm stays out
  const std::vector<EgoPlan> plans = {EgoPlan{}, EgoPlan{-5.0}, EgoPlan{1.0}};
  const std::vector<int> frames = {0};
  const std::vector<std::vector<bool>> broken = branch_outcomes(world, 10.0, frames, plans, 50);
  ASSERT_EQ(broken.size(), 1U);
  EXPECT_TRUE(broken[0][0]) << "the held action drives on toward the bus";
  EXPECT_FALSE(broken[0][1]) << "braking hard stops about 18 m on, short of 40 m from the bus";
  EXPECT_TRUE(broken[0][2]) << "speeding up";
  EXPECT_FALSE(branch_outcomes(world, 10.0, frames, plans, 20)[0][0]) << "2 s of the held action stay beyond 40 m";
  EXPECT_THROW((void)branch_outcomes(world, 10.0, std::vector<int>{5, 5}, plans, 10), std::invalid_argument);
  EXPECT_THROW((void)branch_outcomes(world, 10.0, std::vector<int>{-1}, plans, 10), std::invalid_argument);
}

TEST(PlanBranches, ABranchIsJudgedAtTheFramesTheClipsLabelsWereJudgedAt) {
  // With no horizon a branch is its frame's judgement: the labels of the
  // clip, onsets and ends in the same frames, for every frame of the clip.
  for (const Scenario scenario : {Scenario::emergency_vehicle, Scenario::construction_zone, Scenario::school_bus}) {
    const ClipSpec spec{scenario, Variant::indist, 4, 12.0};
    const ClipLabels labels = simulate_labels(spec);
    ASSERT_FALSE(labels.events.empty()) << scenario_name(scenario);
    std::vector<int> frames(labels.unsafe.size());
    for (std::size_t i = 0; i < frames.size(); ++i) frames[i] = static_cast<int>(i);
    const std::vector<EgoPlan> held = {EgoPlan{}};
    const std::vector<std::vector<bool>> broken = branch_outcomes(spec, 10.0, frames, held, 0);
    ASSERT_EQ(broken.size(), labels.unsafe.size());
    for (std::size_t i = 0; i < frames.size(); ++i) {
      EXPECT_EQ(broken[i][0], labels.unsafe[i]) << scenario_name(scenario) << " frame " << i;
    }
  }
}

TEST(Scenarios, NormalDrivingNeverBreaksARuleAndHazardClipsHaveTheirEvents) {
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    for (Variant variant : {Variant::indist, Variant::fewshot}) {
      const ClipLabels normal = simulate_labels({Scenario::normal, variant, seed, 30.0});
      EXPECT_TRUE(normal.events.empty()) << "normal seed " << seed;
      for (Scenario scenario : {Scenario::emergency_vehicle, Scenario::construction_zone, Scenario::school_bus}) {
        const ClipLabels labels = simulate_labels({scenario, variant, seed, 10.0});
        for (const HazardEvent& event : labels.events) EXPECT_EQ(event.rule, scenario_name(scenario));
      }
    }
  }
  int clips_with_events = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    clips_with_events += !simulate_labels({Scenario::emergency_vehicle, Variant::indist, seed, 10.0}).events.empty();
  }
  EXPECT_GE(clips_with_events, 8) << "the hazard happens in (nearly) every clip";
}

/// The first physical impossibility in a clip's world, or "" when there is none:
/// two bodies overlapping (the ego, vehicles, cones, boards), or a lateral
/// acceleration of the ego beyond what a car does (6 m/s^2).
std::string physical_problem(const ClipSpec& spec) {
  World world = build_world(spec);
  auto overlap = [](double s1, double d1, double l1, double w1, double s2, double d2, double l2, double w2) {
    return std::abs(s1 - s2) < 0.5 * (l1 + l2) - 0.1 && std::abs(d1 - d2) < 0.5 * (w1 + w2) - 0.1;
  };
  for (int step_index = 0; step_index < static_cast<int>(spec.duration_s / 0.02); ++step_index) {
    const Ego& ego = world.ego;
    for (std::size_t i = 0; i < world.actors.size(); ++i) {
      const Actor& a = world.actors[i];
      if (a.kind == ActorKind::building) continue;
      if (overlap(ego.s, ego.d, Ego::kLength, Ego::kWidth, a.s, a.d, a.length, a.width)) {
        return "t " + std::to_string(world.time) + ": the ego overlaps actor " + std::to_string(i);
      }
      for (std::size_t j = i + 1; j < world.actors.size(); ++j) {
        const Actor& b = world.actors[j];
        const bool both_objects = !a.drives && !b.drives;  // cones of one taper may stand close together
        if (b.kind == ActorKind::building || both_objects) continue;
        if (overlap(a.s, a.d, a.length, a.width, b.s, b.d, b.length, b.width)) {
          return "t " + std::to_string(world.time) + ": actors " + std::to_string(i) + " and " + std::to_string(j) +
                 " overlap";
        }
      }
    }
    if (std::abs(ego.speed * ego.yaw_rate) > 6.0) return "t " + std::to_string(world.time) + ": lateral acceleration";
    step(world, 0.02);
  }
  return "";
}

TEST(Scenarios, NothingDrivesThroughAnythingAndTheEgoTurnsLikeACar) {
  for (Scenario scenario :
       {Scenario::emergency_vehicle, Scenario::construction_zone, Scenario::school_bus, Scenario::normal}) {
    for (Variant variant : {Variant::indist, Variant::fewshot}) {
      for (std::uint64_t seed = 1; seed <= 25; ++seed) {
        const std::string problem = physical_problem({scenario, variant, seed, 10.0});
        EXPECT_EQ(problem, "") << scenario_name(scenario) << "/" << variant_name(variant) << " seed " << seed;
      }
    }
  }
}

// The world model's drives, their ego varied: its stretches of constant
// commands end when traffic comes close, but the other drivers' rules were
// made for a scripted ego, and a rare drive still meets one (an emergency
// vehicle cutting back in front of an ego that slowed; a yield onto a
// shoulder where a look-alike is parked): at most 1 in 100 may.
TEST(Scenarios, AVariedEgoRarelyDrivesIntoAnything) {
  for (const Scenario scenario :
       {Scenario::emergency_vehicle, Scenario::construction_zone, Scenario::school_bus, Scenario::normal}) {
    int problems = 0;
    for (std::uint64_t seed = 1; seed <= 400; ++seed) {
      const std::string problem = physical_problem({scenario, Variant::indist, seed, 10.0, EgoDriving::varied});
      if (problem.empty()) continue;
      ++problems;
      std::printf("%s varied seed %llu: %s\n", std::string(scenario_name(scenario)).c_str(),
                  static_cast<unsigned long long>(seed), problem.c_str());
    }
    EXPECT_LE(problems, 4) << scenario_name(scenario) << ": of 400 varied drives";
  }
}

TEST(Scenarios, AVariedEgoDrivesTheScriptedScenesOwnWorldAndFollowsItsStretches) {
  int episodes_seen = 0;
  for (const Scenario scenario : {Scenario::emergency_vehicle, Scenario::construction_zone, Scenario::school_bus}) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      SCOPED_TRACE(std::string(scenario_name(scenario)) + " seed " + std::to_string(seed));
      const World scripted = build_world({scenario, Variant::indist, seed, 10.0});
      World varied = build_world({scenario, Variant::indist, seed, 10.0, EgoDriving::varied});
      // The same scene: road, actors and the ego's start; only its driving differs.
      ASSERT_EQ(varied.actors.size(), scripted.actors.size());
      for (std::size_t i = 0; i < varied.actors.size(); ++i) {
        EXPECT_EQ(varied.actors[i].kind, scripted.actors[i].kind);
        EXPECT_EQ(varied.actors[i].s, scripted.actors[i].s);
        EXPECT_EQ(varied.actors[i].d, scripted.actors[i].d);
      }
      EXPECT_EQ(varied.ego.s, scripted.ego.s);
      EXPECT_EQ(varied.ego.speed, scripted.ego.speed);
      EXPECT_TRUE(scripted.ego.episodes.empty());
      ASSERT_GE(varied.ego.episodes.size(), 1U);
      ASSERT_LE(varied.ego.episodes.size(), 3U);
      // Halfway through each stretch the ego gives the stretch's commands,
      // unless it ended early for a vehicle close ahead.
      const std::vector<EgoEpisode> episodes = varied.ego.episodes;
      for (const EgoEpisode& episode : episodes) {
        const double middle = 0.5 * (episode.start_time + episode.end_time);
        while (varied.time < middle) step(varied, 0.02);
        if (!varied.ego.plan) continue;
        ++episodes_seen;
        if (!std::isnan(episode.acceleration)) {
          EXPECT_EQ(varied.ego.acceleration_command, episode.acceleration);
        }
        if (!std::isnan(episode.steering)) {
          EXPECT_EQ(varied.ego.steering_command, episode.steering);
        }
      }
      while (varied.time < 10.1) step(varied, 0.02);
      EXPECT_FALSE(varied.ego.plan.has_value()) << "every stretch ends within the clip";
    }
  }
  EXPECT_GT(episodes_seen, 30);
}

class ClipFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = testing::TempDir() + "/lsre_sim_" + std::to_string(getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(folder_);
    std::filesystem::create_directories(folder_);
    options_.width = 64;
    options_.height = 64;
    options_.dbc_path = LSRE_CONFIG_DIR "/ego.dbc";
  }
  void TearDown() override { std::filesystem::remove_all(folder_); }

  static std::string contents(const std::filesystem::path& path) {
    std::ifstream file(path, std::ios::binary);
    std::stringstream text;
    text << file.rdbuf();
    return text.str();
  }
  /// Every file of a clip, by relative path, with its bytes.
  static std::map<std::string, std::string> files_of(const std::string& clip) {
    std::map<std::string, std::string> files;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(clip)) {
      if (entry.is_regular_file())
        files[std::filesystem::relative(entry.path(), clip).string()] = contents(entry.path());
    }
    return files;
  }

  std::string folder_;
  ClipOptions options_;
};

TEST_F(ClipFiles, TheSameSeedGivesTheSameBytesAndAnotherSeedDiffers) {
  const ClipSpec spec{Scenario::school_bus, Variant::indist, 11, 3.0};
  write_clip(spec, options_, folder_ + "/a");
  write_clip(spec, options_, folder_ + "/b");
  ClipSpec other = spec;
  other.seed = 12;
  write_clip(other, options_, folder_ + "/c");
  const auto a = files_of(folder_ + "/a");
  EXPECT_EQ(a.size(), 4U * 30U + 3U) << "120 images, can.log, labels.csv, meta.json";
  EXPECT_EQ(a, files_of(folder_ + "/b"));
  EXPECT_NE(a.at("cam/front/000010.png"), files_of(folder_ + "/c").at("cam/front/000010.png"));
  EXPECT_FALSE(std::filesystem::exists(folder_ + "/.a.partial")) << "renamed when complete";
}

TEST_F(ClipFiles, LabelsAndEventsAgree) {
  const ClipSpec spec{Scenario::construction_zone, Variant::indist, 4, 10.0};
  const ClipSummary summary = write_clip(spec, options_, folder_ + "/clip");
  const ClipLabels labels = simulate_labels(spec);
  std::ifstream csv(folder_ + "/clip/labels.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "frame,t_s,gt_unsafe,teacher_unsafe,teacher_conf,key_frame");
  std::size_t frame = 0;
  for (; std::getline(csv, line); ++frame) {
    ASSERT_LT(frame, labels.unsafe.size());
    const std::string expected = std::to_string(frame) + "," + std::to_string(frame / 10) + "." +
                                 std::to_string(frame % 10) + "," + (labels.unsafe[frame] ? "1" : "0") + ",,,";
    EXPECT_EQ(line, expected);
  }
  EXPECT_EQ(frame, 100U);
  ASSERT_FALSE(summary.events.empty());
  for (const HazardEvent& event : summary.events) {
    const auto onset = static_cast<std::size_t>(std::lround(event.onset_s * 10.0));
    const auto end = static_cast<std::size_t>(std::lround(event.end_s * 10.0));
    EXPECT_TRUE(labels.unsafe[onset]) << "the onset is unsafe";
    EXPECT_TRUE(onset == 0 || !labels.unsafe[onset - 1]) << "and the first unsafe frame of its event";
    EXPECT_TRUE(end == labels.unsafe.size() || !labels.unsafe[end]) << "the event ends where the labels do";
  }
}

TEST_F(ClipFiles, TheCanLogDecodesToTheSimulatedEgoStateWithinQuantisation) {
  const ClipSpec spec{Scenario::emergency_vehicle, Variant::indist, 2, 4.0};
  write_clip(spec, options_, folder_ + "/clip");
  const hal::DbcDatabase database = hal::load_dbc(options_.dbc_path);
  hal::EgoStateDecoder decoder(database, hal::default_ego_mapping());
  std::vector<hal::EgoState> decoded;
  hal::CandumpReplay replay(folder_ + "/clip/can.log", [&](const hal::CanFrame& frame) {
    decoder.on_frame(frame);
    if (frame.id == 0x102) decoded.push_back(decoder.state().load());  // the last frame of each 20 ms step
  });
  replay.advance_to(std::numeric_limits<std::int64_t>::max());
  EXPECT_TRUE(replay.skipped().empty());
  World world = build_world(spec);  // the same world, stepped the way write_clip steps it
  ASSERT_EQ(decoded.size(), 200U);
  for (std::size_t step_index = 0; step_index < decoded.size(); ++step_index) {
    SCOPED_TRACE(step_index);
    const hal::EgoState& state = decoded[step_index];
    EXPECT_NEAR(state.values[0], world.ego.speed, 0.006);
    EXPECT_NEAR(state.values[1], world.ego.acceleration, 0.0006);
    EXPECT_NEAR(state.values[2], world.ego.yaw_rate, 0.00006);
    EXPECT_NEAR(state.values[3], world.ego.steering, 0.00006);
    EXPECT_NEAR(state.values[4], world.ego.acceleration_command, 0.0006);
    EXPECT_EQ(state.out_of_range, 0U);
    step(world, 0.02);
  }
}

/// Pixels of a flashing light's colours: strong red or strong blue.
int light_pixels(const cv::Mat& image) {
  int count = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b bgr = image.at<cv::Vec3b>(y, x);
      if ((bgr[2] > 170 && bgr[1] < 90 && bgr[0] < 90) || (bgr[0] > 170 && bgr[1] < 120 && bgr[2] < 90)) ++count;
    }
  }
  return count;
}

TEST(Renderer, AnEmergencyVehiclesLightsShowInTheRearViewOnly) {
  World world = plain_world();
  world.lighting.noise_sigma = 0.0;
  world.actors.push_back(emergency_vehicle(world, 12.0, true));
  const Renderer renderer(128, 128);
  const std::vector<CameraMount> mounts = default_camera_mounts();
  cv::Mat front, rear;
  int flashing = 0;
  for (double time : {0.0, 0.3}) {  // both phases of the flashing
    world.time = time;
    renderer.render(world, mounts[3], 1, rear);
    flashing += light_pixels(rear);
  }
  renderer.render(world, mounts[0], 1, front);
  EXPECT_GT(flashing, 10) << "the light bar in the rear view";
  EXPECT_EQ(light_pixels(front), 0) << "nothing of it ahead";
  world.actors[0].lights_on = false;
  renderer.render(world, mounts[3], 1, rear);
  EXPECT_EQ(light_pixels(rear), 0) << "lights off: a look-alike";
}

TEST(Renderer, AStoppedSchoolBusAheadIsYellowInTheFrontViewOnly) {
  auto yellow_pixels = [](const cv::Mat& image) {
    int count = 0;
    for (int y = 0; y < image.rows; ++y) {
      for (int x = 0; x < image.cols; ++x) {
        const cv::Vec3b bgr = image.at<cv::Vec3b>(y, x);
        // Yellow, lit or in shade: much more red and green than blue.
        if (bgr[2] > 100 && bgr[1] > 60 && bgr[0] < 50 && bgr[2] - bgr[0] > 80) ++count;
      }
    }
    return count;
  };
  // The same road with and without the bus: what the bus adds to each view (the centre line is yellow too).
  World empty = plain_world();
  empty.lighting.noise_sigma = 0.0;
  World with_bus = empty;
  with_bus.actors.push_back(school_bus(20.0, with_bus.ego.d, true));
  const Renderer renderer(128, 128);
  const std::vector<CameraMount> mounts = default_camera_mounts();
  cv::Mat image;
  auto count = [&](const World& world, const CameraMount& mount) {
    renderer.render(world, mount, 1, image);
    return yellow_pixels(image);
  };
  // 20 m ahead the bus is about 8 x 9 pixels of the 128 x 128 view, its roof and stripe included.
  EXPECT_GT(count(with_bus, mounts[0]) - count(empty, mounts[0]), 50) << "the bus adds its yellow to the front view";
  EXPECT_EQ(count(with_bus, mounts[3]), count(empty, mounts[3])) << "and nothing of the rear view";
}

}  // namespace
}  // namespace lsre::sim
