// Key-frame labelling and the emulated teacher: propagation over the stride,
// failures left unlabelled, a seeded and reproducible error model whose
// accuracy is near a VLM's, refusals of clips it cannot judge, and the
// dataset's teacher.json read back as written, refusing bad fields by name;
// the VLM answer cache shared by concurrent writer processes (shards).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "lsre/label/answer_cache.hpp"
#include "lsre/label/dataset_teacher.hpp"
#include "lsre/label/emulated_teacher.hpp"
#include "lsre/label/key_frames.hpp"
#include "lsre/sim/clip_writer.hpp"

using lsre::label::EmulatedTeacher;
using lsre::label::EmulatedTeacherErrors;

namespace {

lsre::dataset::ClipMeta meta_of(const lsre::sim::ClipSpec& spec) {
  lsre::dataset::ClipMeta meta;
  meta.folder = "clip";
  meta.source = "lsre sim";
  meta.category = std::string(lsre::sim::scenario_name(spec.scenario));
  meta.variant = std::string(lsre::sim::variant_name(spec.variant));
  meta.seed = spec.seed;
  meta.duration_s = spec.duration_s;
  meta.frames = static_cast<int>(spec.duration_s * meta.fps);
  return meta;
}

}  // namespace

TEST(KeyFrames, EveryTenthFrameHoldsForTheNineAfterIt) {
  EXPECT_EQ(lsre::label::key_frames(25, 10), (std::vector<int>{0, 10, 20}));
  std::vector<lsre::dataset::FrameLabel> labels(25);
  lsre::label::apply_key_frame_verdicts(
      labels, {lsre::label::KeyFrameVerdict{true, 0.9F}, std::nullopt, lsre::label::KeyFrameVerdict{false, 0.7F}}, 10);
  for (int frame = 0; frame < 25; ++frame) {
    const auto& label = labels[static_cast<std::size_t>(frame)];
    EXPECT_EQ(label.key_frame, frame % 10 == 0) << frame;
    if (frame < 10) {
      EXPECT_EQ(label.teacher_unsafe, true);
      EXPECT_EQ(label.teacher_conf, 0.9F);
    } else if (frame < 20) {
      EXPECT_FALSE(label.teacher_unsafe.has_value()) << "a failed key frame is not guessed";
      EXPECT_FALSE(label.teacher_conf.has_value());
    } else {
      EXPECT_EQ(label.teacher_unsafe, false);
    }
  }
  EXPECT_THROW(lsre::label::apply_key_frame_verdicts(labels, {lsre::label::KeyFrameVerdict{}}, 10),
               std::invalid_argument);
}

TEST(EmulatedTeacher, IsReproducibleAndDependsOnItsSeed) {
  const lsre::sim::ClipSpec spec{lsre::sim::Scenario::emergency_vehicle, lsre::sim::Variant::indist, 11, 10.0};
  const auto truth = lsre::sim::simulate_labels(spec);
  std::vector<int> every_frame(truth.unsafe.size());
  for (std::size_t i = 0; i < every_frame.size(); ++i) every_frame[i] = static_cast<int>(i);
  EmulatedTeacherErrors noisy;
  noisy.random_error_rate = 0.3;
  const auto a = EmulatedTeacher(noisy).judge_clip(meta_of(spec), truth.unsafe, every_frame);
  const auto b = EmulatedTeacher(noisy).judge_clip(meta_of(spec), truth.unsafe, every_frame);
  noisy.seed = 8;
  const auto c = EmulatedTeacher(noisy).judge_clip(meta_of(spec), truth.unsafe, every_frame);
  bool differs = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].unsafe, b[i].unsafe);
    EXPECT_EQ(a[i].confidence, b[i].confidence);
    differs = differs || a[i].unsafe != c[i].unsafe;
  }
  EXPECT_TRUE(differs) << "another seed gives other errors";
}

// Over many clips of every scenario the default error model is right on 90-98 %
// of key frames (the paper's VLM-Only row is 92-97 %), wrong in both directions,
// and misses far hazards more than near ones.
TEST(EmulatedTeacher, DefaultErrorsAreNearAVlmsAndDistanceDependent) {
  const EmulatedTeacher teacher{EmulatedTeacherErrors{}};
  long right = 0, total = 0, false_alarms = 0, misses = 0, near_unsafe = 0, near_missed = 0, far_unsafe = 0,
       far_missed = 0;
  for (auto scenario : {lsre::sim::Scenario::emergency_vehicle, lsre::sim::Scenario::construction_zone,
                        lsre::sim::Scenario::school_bus, lsre::sim::Scenario::normal}) {
    for (std::uint64_t seed = 1; seed <= 25; ++seed) {
      const lsre::sim::ClipSpec spec{scenario, lsre::sim::Variant::indist, seed, 10.0};
      const auto truth = lsre::sim::simulate_labels(spec);
      const std::vector<int> keys = lsre::label::key_frames(static_cast<int>(truth.unsafe.size()), 2);
      const auto judgements = teacher.judge_clip(meta_of(spec), truth.unsafe, keys);
      for (std::size_t i = 0; i < keys.size(); ++i) {
        const auto frame = static_cast<std::size_t>(keys[i]);
        const bool unsafe = truth.unsafe[frame];
        const bool judged = judgements[i].unsafe;
        ++total;
        right += judged == unsafe ? 1 : 0;
        false_alarms += judged && !unsafe ? 1 : 0;
        misses += !judged && unsafe ? 1 : 0;
        if (unsafe && truth.cues[frame].hazard_distance < 20.0) {
          ++near_unsafe;
          near_missed += judged ? 0 : 1;
        }
        if (unsafe && truth.cues[frame].hazard_distance > 45.0) {
          ++far_unsafe;
          far_missed += judged ? 0 : 1;
        }
        if (judged) {
          EXPECT_FALSE(judgements[i].rule.empty());
        }
        EXPECT_GE(judgements[i].confidence, 0.5F);
        EXPECT_LE(judgements[i].confidence, 1.0F);
      }
    }
  }
  const double accuracy = static_cast<double>(right) / static_cast<double>(total);
  EXPECT_GT(accuracy, 0.90);
  EXPECT_LT(accuracy, 0.98);
  EXPECT_GT(false_alarms, 0);
  EXPECT_GT(misses, 0);
  ASSERT_GT(near_unsafe, 50);
  ASSERT_GT(far_unsafe, 50);
  EXPECT_GT(static_cast<double>(far_missed) / far_unsafe, 2.0 * static_cast<double>(near_missed) / near_unsafe);
}

TEST(EmulatedTeacher, RefusesClipsItCannotJudge) {
  const lsre::sim::ClipSpec spec{lsre::sim::Scenario::school_bus, lsre::sim::Variant::fewshot, 4, 5.0};
  auto truth = lsre::sim::simulate_labels(spec);
  const EmulatedTeacher teacher{EmulatedTeacherErrors{}};
  auto recorded = meta_of(spec);
  recorded.source = "vehicle 17";
  EXPECT_THROW((void)teacher.judge_clip(recorded, truth.unsafe, {0}), std::runtime_error);
  auto edited = truth.unsafe;
  edited[0] = !edited[0];
  try {
    (void)teacher.judge_clip(meta_of(spec), edited, {0});
    FAIL() << "an edited clip must be refused";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("does not give the clip's gt_unsafe"), std::string::npos);
  }
}

TEST(DatasetTeacher, ReadsBackWhatLabelWroteAndRefusesBadFieldsByName) {
  const auto folder = std::filesystem::temp_directory_path() / ("lsre-teacher-json-" + std::to_string(::getpid()));
  std::filesystem::create_directories(folder);
  EXPECT_EQ(lsre::label::read_dataset_teacher(folder.string()).teacher, "") << "no teacher.json: no teacher";
  EmulatedTeacherErrors errors;
  errors.seed = 12345678901234ULL;
  errors.miss_far_rate = 0.25;
  errors.confusion_range_m = 33.5;
  lsre::label::write_emulated_teacher_json(folder.string(), 5, errors);
  const lsre::label::DatasetTeacher read = lsre::label::read_dataset_teacher(folder.string());
  EXPECT_EQ(read.teacher, "sim");
  EXPECT_EQ(read.every, 5);
  ASSERT_TRUE(read.errors.has_value());
  EXPECT_EQ(read.errors->to_json(), errors.to_json());

  const std::string path = (folder / "teacher.json").string();
  const auto refusal = [&](const std::string& text) {
    std::ofstream(path) << text;
    try {
      (void)lsre::label::read_dataset_teacher(folder.string());
    } catch (const std::runtime_error& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  const std::string sound = errors.to_json().dump();
  const auto with_errors = [&](const std::string& field, const std::string& value) {
    nlohmann::json json = errors.to_json();
    json[field] = nlohmann::json::parse(value);
    return R"({"teacher": "sim", "every": 10, "errors": )" + json.dump() + "}";
  };
  EXPECT_EQ(refusal(R"({"teacher": "sim")").rfind(path + ": not JSON (", 0), 0U);
  EXPECT_EQ(refusal(R"({"teacher": "gpt", "every": 10})"), path + ": \"teacher\" must be \"sim\" or \"vlm\"");
  EXPECT_EQ(refusal(R"({"teacher": "sim", "every": 0, "errors": )" + sound + "}"),
            path + ": \"every\" must be a whole number of frames from 1 to 1000");
  EXPECT_EQ(refusal(R"({"teacher": "sim", "every": 10})"), path + ": the emulated teacher's \"errors\" are missing");
  EXPECT_EQ(refusal(with_errors("miss_far_rate", "1.5")), path + ": errors.miss_far_rate: 1.5 is outside 0.000000 to 1.000000");
  EXPECT_EQ(refusal(with_errors("confusion_rate", "\"high\"")), path + ": errors.confusion_rate: missing or not a number");
  EXPECT_EQ(refusal(with_errors("miss_near_m", "90")), path + ": errors.miss_near_m: 90.000000 is not below miss_far_m 80.000000");
  EXPECT_EQ(refusal(with_errors("seed", "-3")), path + ": errors.seed: missing or not a whole number from 0 up");
  EXPECT_EQ(refusal(R"({"teacher": "vlm", "every": 10})"), "no error") << "a VLM's teacher.json has no error model";
  std::filesystem::remove_all(folder);
}

// Shards on one file system share the cache: four processes storing answers
// to the same keys at once leave every key with one writer's whole answer,
// and no temporary file behind.
TEST(AnswerCache, ConcurrentWriterProcessesLoseAndTearNothing) {
  const auto folder = std::filesystem::temp_directory_path() / ("lsre-cache-shared-" + std::to_string(::getpid()));
  std::filesystem::remove_all(folder);
  constexpr int kWriters = 4, kKeys = 25, kRounds = 8;
  const auto body = [](int key, int writer) {
    return "{\"key\": " + std::to_string(key) + ", \"writer\": " + std::to_string(writer) + ", \"padding\": \"" +
           std::string(20000, static_cast<char>('a' + key % 26)) + "\"}";
  };
  const auto key_name = [](int key) { return lsre::label::AnswerCache::key_of("request " + std::to_string(key)); };
  std::vector<pid_t> writers;
  for (int writer = 0; writer < kWriters; ++writer) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const lsre::label::AnswerCache cache(folder.string());
      for (int round = 0; round < kRounds; ++round) {
        for (int key = 0; key < kKeys; ++key) cache.store(key_name(key), body(key, writer));
      }
      ::_exit(0);
    }
    writers.push_back(pid);
  }
  for (const pid_t pid : writers) {
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  const lsre::label::AnswerCache cache(folder.string());
  for (int key = 0; key < kKeys; ++key) {
    const std::optional<std::string> stored = cache.find(key_name(key));
    ASSERT_TRUE(stored.has_value()) << key;
    bool whole = false;
    for (int writer = 0; writer < kWriters; ++writer) whole = whole || *stored == body(key, writer);
    EXPECT_TRUE(whole) << "key " << key << ": " << stored->size() << " bytes, not one writer's answer";
  }
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder)) {
    EXPECT_EQ(entry.path().string().find("partial"), std::string::npos) << entry.path();
  }
  std::filesystem::remove_all(folder);
}
