// Clips on disk: labels.csv read strictly and written back unchanged,
// meta.json errors that name the key, ego samples decoded from can.log; and
// shards of a job over clips: each clip in exactly one, balanced, stable
// whatever else is listed, the index taken from Kubernetes or Slurm; and
// which of lsred's recordings training takes, and why not the others.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "lsre/dataset/clip.hpp"
#include "lsre/dataset/labels_csv.hpp"
#include "lsre/dataset/recordings.hpp"
#include "lsre/dataset/shard.hpp"
#include "lsre/dataset/splits.hpp"
#include "lsre/sim/clip_writer.hpp"

namespace fs = std::filesystem;
using lsre::dataset::FrameLabel;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path path = fs::temp_directory_path() / ("lsre_dataset_test_" + name);
  fs::remove_all(path);
  fs::create_directories(path);
  return path;
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::exception& error) {
    return error.what();
  }
  return "(no error)";
}

}  // namespace

TEST(LabelsCsv, WritesAndReadsBackEveryField) {
  const fs::path folder = scratch("roundtrip");
  std::vector<FrameLabel> labels(3);
  labels[0] = {0, 0.0, false, true, 0.875F, true};
  labels[1] = {1, 0.1, true, std::nullopt, std::nullopt, false};
  labels[2] = {2, 0.2, std::nullopt, false, 0.5F, false};
  const std::string path = (folder / "labels.csv").string();
  lsre::dataset::write_labels_csv(path, labels);
  const std::vector<FrameLabel> read = lsre::dataset::read_labels_csv(path);
  ASSERT_EQ(read.size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(read[i].frame, labels[i].frame);
    EXPECT_NEAR(read[i].t_s, labels[i].t_s, 1e-9);
    EXPECT_EQ(read[i].gt_unsafe, labels[i].gt_unsafe);
    EXPECT_EQ(read[i].teacher_unsafe, labels[i].teacher_unsafe);
    EXPECT_EQ(read[i].teacher_conf, labels[i].teacher_conf);
    EXPECT_EQ(read[i].key_frame, labels[i].key_frame);
  }
  EXPECT_FALSE(fs::exists(path + ".partial"));
}

TEST(LabelsCsv, RefusesBadRowsNamingTheLine) {
  const fs::path folder = scratch("bad");
  const std::string path = (folder / "labels.csv").string();
  const std::string header = "frame,t_s,gt_unsafe,teacher_unsafe,teacher_conf,key_frame\n";
  write_text(path, header + "0,0.0,1,,,\n1,0.1,2,,,\n");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::read_labels_csv(path); }).find("labels.csv:3: gt_unsafe must be 0, 1"),
            std::string::npos);
  write_text(path, header + "0,0.0,1,,,\n2,0.2,1,,,\n");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::read_labels_csv(path); }).find(":3: expected frame 1, got 2"),
            std::string::npos);
  write_text(path, header + "0,0.0,1,1,1.5,1\n");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::read_labels_csv(path); }).find("teacher_conf must be in [0, 1]"),
            std::string::npos);
  write_text(path, header + "0,0.0,1\n");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::read_labels_csv(path); }).find("expected 6 fields, got 3"),
            std::string::npos);
  write_text(path, header + "0,0.0,1,,,\n1,0.2,1,,,\n2,0.1,1,,,\n");
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::read_labels_csv(path);
            }).find(":4: t_s 0.100000 must be at least 1 ms after"),
            std::string::npos)
      << "time runs backwards";
  write_text(path, header + "0,-0.1,1,,,\n");
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::read_labels_csv(path);
            }).find(":2: t_s -0.100000 must be at least 1 ms after"),
            std::string::npos);
  write_text(path, header + "0,0.0,1,,,\n1,1e110,1,,,\n");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::read_labels_csv(path); }).find(":3: t_s "), std::string::npos)
      << "a time too large to write back (found by the labels_csv fuzzer)";
  write_text(path, header + "0,0.0,1,,,\n1,0.0004,1,,,\n");
  EXPECT_NE(
      error_of([&] { (void)lsre::dataset::read_labels_csv(path); }).find(":3: t_s 0.000400 must be at least 1 ms"),
      std::string::npos)
      << "times closer than a row's milliseconds would write back equal";
  write_text(path, header + "1e20,0.0,1,,,\n");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::read_labels_csv(path); }).find(":2: frame must be a whole number in"),
            std::string::npos);
  write_text(path, "frame,t,gt\n0,0,1\n");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::read_labels_csv(path); }).find(":1: expected the header"),
            std::string::npos);
}

TEST(ClipMeta, NamesTheMissingKey) {
  const fs::path folder = scratch("meta");
  write_text(folder / "meta.json", R"({"source": "lsre sim", "category": "normal", "fps": 10, "cameras": []})");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::load_clip_meta(folder.string()); }).find("missing key \"frames\""),
            std::string::npos);
  write_text(folder / "meta.json", R"({"source": "lsre sim", "category": "normal", "fps": "ten", "frames": 3})");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::load_clip_meta(folder.string()); }).find("\"fps\" has the wrong type"),
            std::string::npos);
}

TEST(ClipMeta, RefusesNumbersThatWrapNamesThatArePathsAndFilesTooDeep) {
  const fs::path folder = scratch("meta_hostile");
  const std::string base = R"("source": "lsre sim", "category": "normal", "variant": "indist", "fps": 10, )"
                           R"("can_log_start_ns": 0, )";
  auto refusal = [&](const std::string& rest) {
    write_text(folder / "meta.json", "{" + base + rest + "}");
    return error_of([&] { (void)lsre::dataset::load_clip_meta(folder.string()); });
  };
  const std::string views = R"("cameras": [{"name": "front"}])";
  EXPECT_NE(refusal(R"("frames": 4294967297, "seed": 1, )" + views).find("key \"frames\" is out of range (4294967297)"),
            std::string::npos);
  EXPECT_NE(refusal(R"("frames": 10, "seed": -1, )" + views).find("key \"seed\" is out of range (-1)"),
            std::string::npos);
  EXPECT_NE(refusal(R"("frames": 10, "seed": 1e400, )" + views).find("meta.json: not JSON"), std::string::npos)
      << "a number beyond double: nlohmann's out_of_range, as a named error";
  for (const std::string name : {"", "..", "../../etc", "cam/front"}) {
    EXPECT_NE(refusal(R"("frames": 10, "seed": 1, "cameras": [{"name": ")" + name + R"("}])")
                  .find("cameras[0].name \"" + name + "\" is not a folder name"),
              std::string::npos)
        << name;
  }
  EXPECT_NE(refusal(R"("frames": 10, "seed": 1, "cameras": [{"name": "front"}, {"name": "front"}])")
                .find("cameras[1].name \"front\" is given twice"),
            std::string::npos);
  write_text(folder / "meta.json", std::string(100000, '[') + std::string(100000, ']'));
  EXPECT_NE(
      error_of([&] { (void)lsre::dataset::load_clip_meta(folder.string()); }).find("nested deeper than 32 levels"),
      std::string::npos);
}

TEST(Splits, WrittenSplitsReadBackOverallAndPerCategoryInOrder) {
  const fs::path folder = scratch("splits_written");
  for (const char* clip : {"bus_0", "bus_1", "bus_2", "bus_3", "drive_0"}) fs::create_directories(folder / clip);
  lsre::dataset::write_splits(folder.string(), {{"bus_1", "school_bus/indist", "train"},
                                                {"bus_3", "school_bus/indist", "unlabelled"},
                                                {"bus_0", "school_bus/indist", "train"},
                                                {"drive_0", "normal/indist", "val"},
                                                {"bus_2", "school_bus/fewshot", "test"}});
  const lsre::dataset::DatasetSplits splits = lsre::dataset::load_splits(folder.string());
  EXPECT_EQ(splits.all.train, (std::vector<std::string>{"bus_1", "bus_0"}));
  EXPECT_EQ(splits.all.val, (std::vector<std::string>{"drive_0"}));
  EXPECT_EQ(splits.all.test, (std::vector<std::string>{"bus_2"}));
  EXPECT_EQ(splits.all.unlabelled, (std::vector<std::string>{"bus_3"}));
  ASSERT_EQ(splits.by_category.size(), 3U);
  EXPECT_EQ(splits.by_category.at("school_bus/indist").train, (std::vector<std::string>{"bus_1", "bus_0"}));
  EXPECT_EQ(splits.by_category.at("school_bus/indist").unlabelled, (std::vector<std::string>{"bus_3"}));
  EXPECT_TRUE(splits.by_category.at("school_bus/indist").test.empty());
  EXPECT_EQ(splits.by_category.at("school_bus/fewshot").test, (std::vector<std::string>{"bus_2"}));
  EXPECT_THROW(lsre::dataset::write_splits(folder.string(), {{"bus_0", "school_bus/indist", "validation"}}),
               std::invalid_argument);
  EXPECT_THROW(lsre::dataset::write_splits((folder / "no_such_folder").string(), {}), std::runtime_error);
}

TEST(Splits, RefusesAClipThatIsNotThere) {
  const fs::path folder = scratch("splits");
  fs::create_directories(folder / "a");
  write_text(folder / "splits.json", R"({"train": ["a"], "val": ["b"], "test": []})");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::load_splits(folder.string()); }).find("clip \"b\" is not a folder"),
            std::string::npos);
  write_text(folder / "splits.json", R"({"train": ["a"], "test": ["a"]})");
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::load_splits(folder.string());
            }).find("clip \"a\" is listed in train and in test"),
            std::string::npos);
  // An unlabelled drive that is also a training clip would have its labels read after all.
  write_text(folder / "splits.json", R"({"train": ["a"], "unlabelled": ["a"]})");
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::load_splits(folder.string());
            }).find("clip \"a\" is listed in train and in unlabelled"),
            std::string::npos);
  write_text(folder / "splits.json", R"({"train": ["a"], "valid": []})");
  EXPECT_NE(error_of([&] { (void)lsre::dataset::load_splits(folder.string()); }).find("unknown key \"valid\""),
            std::string::npos);
  write_text(folder / "splits.json", R"({"train": ["../splits"]})");
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::load_splits(folder.string());
            }).find("train: \"../splits\" is not a clip folder name of the dataset"),
            std::string::npos);
  write_text(folder / "splits.json", R"({"train": ["a"], "by_category": {"normal/indist": {"val": ["a"]}}})");
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::load_splits(folder.string());
            }).find("by_category.normal/indist.val: clip \"a\" is in train overall"),
            std::string::npos);
  fs::create_directories(folder / "forgotten");
  write_text(folder / "forgotten" / "meta.json", "{}");
  write_text(folder / "splits.json", R"({"train": ["a"]})");
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::load_splits(folder.string());
            }).find("clip \"forgotten\" is in no split (add it to train, val, test or unlabelled"),
            std::string::npos);
  fs::remove_all(folder / "forgotten");
  write_text(folder / "splits.json", R"({"train": ["a"], "by_category": {"normal/indist": {"train": ["a"]}}})");
  const lsre::dataset::DatasetSplits splits = lsre::dataset::load_splits(folder.string());
  EXPECT_EQ(splits.all.train, std::vector<std::string>{"a"});
  EXPECT_EQ(splits.by_category.at("normal/indist").train, std::vector<std::string>{"a"});
}

// The decoded ego state follows the simulation: the speed a vehicle that brakes
// for a school bus must fall, and every sample must be within the DBC's range.
TEST(ClipEgo, DecodesOneSamplePerFrameFromCanLog) {
  const fs::path folder = scratch("ego");
  lsre::sim::ClipOptions options;
  options.width = options.height = 16;
  options.dbc_path = std::string(LSRE_CONFIG_DIR) + "/ego.dbc";
  const lsre::sim::ClipSpec spec{lsre::sim::Scenario::school_bus, lsre::sim::Variant::indist, 3, 4.0};
  lsre::sim::write_clip(spec, options, (folder / "clip").string());
  const lsre::dataset::ClipMeta meta = lsre::dataset::load_clip_meta((folder / "clip").string());
  EXPECT_EQ(meta.frames, 40);
  EXPECT_EQ(meta.views, (std::vector<std::string>{"front", "left", "right", "rear"}));
  const auto samples = lsre::dataset::read_clip_ego(meta, options.dbc_path);
  ASSERT_EQ(samples.size(), 40U);
  EXPECT_GT(samples[0].ego[0], 5.0F) << "the ego starts at speed";
  bool changes = false;
  for (const auto& sample : samples) {
    for (float value : sample.ego) EXPECT_TRUE(std::isfinite(value));
    changes = changes || sample.ego[0] != samples[0].ego[0];
  }
  EXPECT_TRUE(changes) << "one sample per frame, not one for the whole clip";
  EXPECT_EQ(lsre::dataset::view_image_path(meta.folder, "rear", 39), (folder / "clip/cam/rear/000039.png").string());

  // A log that stops after 1 s: frame 12 (1.2 s) is 220 ms after the last value, stale as the daemon judges it.
  {
    std::ifstream in(folder / "clip/can.log");
    std::string kept, line;
    for (int i = 0; i < 150 && std::getline(in, line); ++i) kept += line + "\n";
    in.close();
    std::ofstream(folder / "clip/can.log", std::ios::trunc) << kept;
  }
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::read_clip_ego(meta, options.dbc_path);
            }).find("frame 12: no valid speed logged in the 200 ms before it"),
            std::string::npos);
  // A log that stops early leaves later frames without a value: refused, not guessed.
  std::ofstream(folder / "clip/can.log", std::ios::trunc) << "";
  EXPECT_NE(
      error_of([&] { (void)lsre::dataset::read_clip_ego(meta, options.dbc_path); }).find("frame 0: no valid speed"),
      std::string::npos);
}

TEST(Shard, EveryClipIsInExactlyOneShardAndTheShardsAreBalanced) {
  std::vector<std::string> clips;
  for (const char* category : {"emergency_vehicle", "construction_zone", "school_bus", "normal"}) {
    for (int i = 0; i < 250; ++i) {
      char name[64];
      std::snprintf(name, sizeof(name), "%s_indist_%04d", category, i);
      clips.emplace_back(name);
    }
  }
  for (int count = 1; count <= 7; ++count) {
    std::vector<int> sizes(static_cast<std::size_t>(count));
    for (const std::string& clip : clips) {
      int owners = 0;
      for (int index = 0; index < count; ++index) {
        if (lsre::dataset::Shard{index, count}.owns(clip)) {
          ++owners;
          ++sizes[static_cast<std::size_t>(index)];
        }
      }
      ASSERT_EQ(owners, 1) << clip << " in " << count << " shards";
    }
    const double fair = static_cast<double>(clips.size()) / count;
    for (int index = 0; index < count; ++index) {
      EXPECT_NEAR(sizes[static_cast<std::size_t>(index)], fair, 0.15 * fair) << index << "/" << count;
    }
  }
  // A clip's shard is a function of its name alone: no listing order, no other clip, changes it.
  const lsre::dataset::Shard shard{2, 4};
  EXPECT_EQ(shard.owns("school_bus_indist_0042"), shard.owns(std::string("school_bus_indist_0042")));
  int names_in_a_row = 0;  // consecutive names do not all land together
  for (int i = 0; i < 8; ++i) names_in_a_row += shard.owns(clips[static_cast<std::size_t>(i)]) ? 1 : 0;
  EXPECT_LT(names_in_a_row, 8);
}

TEST(Shard, IsParsedOrTakenFromTheSchedulerAndRefusedByName) {
  const lsre::dataset::Shard parsed = lsre::dataset::parse_shard("2/5");
  EXPECT_EQ(parsed.index, 2);
  EXPECT_EQ(parsed.count, 5);
  EXPECT_EQ(parsed.name(), "2/5");
  for (const char* bad : {"5/5", "-1/4", "1/0", "1", "a/4", "1/4x", "", "1/100001"}) {
    EXPECT_NE(error_of([&] { (void)lsre::dataset::parse_shard(bad); }).find("expected INDEX/COUNT"), std::string::npos)
        << bad;
  }
  const auto environment = [](std::map<std::string, std::string> values) {
    return [values](const char* name) {
      const auto value = values.find(name);
      return value == values.end() ? std::string() : value->second;
    };
  };
  EXPECT_EQ(lsre::dataset::shard_from_environment(4, environment({{"JOB_COMPLETION_INDEX", "3"}})).index, 3);
  const auto slurm = lsre::dataset::shard_from_environment(
      4, environment({{"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_MIN", "1"}}));
  EXPECT_EQ(slurm.index, 1) << "an array 1-4 is shards 0-3";
  EXPECT_EQ(lsre::dataset::shard_from_environment(4, environment({{"SLURM_ARRAY_TASK_ID", "0"}})).index, 0);
  EXPECT_EQ(
      lsre::dataset::shard_from_environment(
          4, environment({{"SLURM_ARRAY_TASK_ID", "6"}, {"SLURM_ARRAY_TASK_MIN", "0"}, {"SLURM_ARRAY_TASK_STEP", "2"}}))
          .index,
      3)
      << "an array 0-6:2 is shards 0-3";
  EXPECT_EQ(lsre::dataset::chosen_shard("", 0).count, 1) << "no option: the whole job";
  EXPECT_EQ(lsre::dataset::chosen_shard("1/3", 0).index, 1);
  EXPECT_EQ(lsre::dataset::chosen_shard("", 4, environment({{"JOB_COMPLETION_INDEX", "2"}})).index, 2);
  EXPECT_NE(error_of([&] { (void)lsre::dataset::chosen_shard("1/3", 3); }).find("give one"), std::string::npos);
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::shard_from_environment(4, environment({}));
            }).find("neither JOB_COMPLETION_INDEX"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::shard_from_environment(4, environment({{"JOB_COMPLETION_INDEX", "4"}}));
            }).find("JOB_COMPLETION_INDEX=4 is not a shard index below --shards 4"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              (void)lsre::dataset::shard_from_environment(4, environment({{"SLURM_ARRAY_TASK_ID", "x"}}));
            }).find("SLURM_ARRAY_TASK_ID=x (SLURM_ARRAY_TASK_MIN=0, SLURM_ARRAY_TASK_STEP=1) is not a task"),
            std::string::npos);
}

TEST(Recordings, TrainingTakesLabelledRecordingsWithAnEgoStateAtEveryFrameAndSaysWhyNotTheOthers) {
  const fs::path spool = scratch("recordings");
  lsre::sim::ClipOptions options;
  options.width = options.height = 16;
  options.dbc_path = std::string(LSRE_CONFIG_DIR) + "/ego.dbc";
  // Simulated clips made into recordings as lsred writes them: no ground truth, source lsred.
  const auto recording = [&](const std::string& name, bool labelled) {
    const fs::path folder = spool / name;
    lsre::sim::write_clip({lsre::sim::Scenario::school_bus, lsre::sim::Variant::indist, 3, 4.0}, options,
                          folder.string());
    nlohmann::json meta = nlohmann::json::parse(std::ifstream(folder / "meta.json"));
    meta["source"] = "lsred";
    meta["category"] = "unknown";
    meta.erase("events");
    std::ofstream(folder / "meta.json", std::ios::trunc) << meta.dump();
    std::vector<FrameLabel> labels = lsre::dataset::read_labels_csv((folder / "labels.csv").string());
    for (FrameLabel& label : labels) {
      label.gt_unsafe.reset();
      if (labelled) label.teacher_unsafe = label.frame >= 20;
    }
    if (labelled) {
      lsre::dataset::write_labels_csv((folder / "labels.csv").string(), labels);
    } else {
      fs::remove(folder / "labels.csv");
    }
    return folder;
  };
  recording("20261221T000001.000Z-tick00000010-unsafe", true);
  const fs::path fault = recording("20261221T000002.000Z-tick00000020-fault", true);
  recording("20261221T000003.000Z-tick00000030-external", false);
  lsre::sim::write_clip({lsre::sim::Scenario::normal, lsre::sim::Variant::indist, 4, 2.0}, options,
                        (spool / "20261221T000004.000Z-a-simulated-clip").string());
  fs::create_directories(spool / ".partial-20261221T000005.000Z-tick00000050-unsafe");
  // The fault recording's CAN log stops after 1 s: frames from 12 on have no ego state.
  {
    std::ifstream in(fault / "can.log");
    std::string kept, line;
    for (int i = 0; i < 150 && std::getline(in, line); ++i) kept += line + "\n";
    in.close();
    std::ofstream(fault / "can.log", std::ios::trunc) << kept;
  }
  const auto logged =
      lsre::dataset::read_clip_ego_as_logged(lsre::dataset::load_clip_meta(fault.string()), options.dbc_path);
  ASSERT_EQ(logged.size(), 40U);
  EXPECT_TRUE(logged[11].valid());
  EXPECT_FALSE(logged[12].valid()) << "marked, not refused";
  EXPECT_FALSE(logged[39].valid());

  EXPECT_EQ(lsre::dataset::recordings_in(spool.string()).size(), 4U) << "the partial one is not a recording";
  const lsre::dataset::RecordingSelection selection =
      lsre::dataset::select_training_recordings(spool.string(), options.dbc_path);
  ASSERT_EQ(selection.taken.size(), 1U);
  EXPECT_EQ(fs::path(selection.taken[0]).filename(), "20261221T000001.000Z-tick00000010-unsafe");
  EXPECT_EQ(selection.taken_frames, 40);
  EXPECT_EQ(selection.labelled_frames, 40);
  ASSERT_EQ(selection.skipped.size(), 3U);
  EXPECT_NE(selection.skipped[0].reason.find("frame 12: no valid speed"), std::string::npos)
      << selection.skipped[0].reason;
  EXPECT_NE(selection.skipped[1].reason.find("not labelled yet"), std::string::npos) << selection.skipped[1].reason;
  EXPECT_NE(selection.skipped[2].reason.find("not one of lsred's recordings"), std::string::npos)
      << selection.skipped[2].reason;
  EXPECT_NE(error_of([&] { (void)lsre::dataset::recordings_in((spool / "nothing").string()); }).find("not a folder"),
            std::string::npos);
  fs::remove_all(spool);
}
