// score_recording on a recording written by hand (the format lsred's
// recorder writes): the monitor's recorded state against the teacher's
// labels, FAULT frames left out, each count by hand; the files refused by
// name when they are not a recording's or disagree on the frame count.
#include "lsre/eval/recording_score.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace lsre::eval {
namespace {

namespace fs = std::filesystem;

class RecordingScoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    spool_ = fs::path(testing::TempDir()) / ("lsre_recording_score_" + std::to_string(getpid()));
    fs::remove_all(spool_);
    folder_ = spool_ / "20261221T000000.000Z-tick00000005-unsafe";
    fs::create_directories(folder_);
  }
  void TearDown() override { fs::remove_all(spool_); }

  void write_meta(const std::string& source, int frames) {
    std::ofstream(folder_ / "meta.json") << R"({"source": ")" << source
                                         << R"(", "category": "unknown", "fps": 10.0, "frames": )" << frames
                                         << R"(, "can_log_start_ns": 0, "cameras": [{"name": "front"}],
              "recording": {"triggers": [{"tick": 5, "triggers": "unsafe"}, {"tick": 7, "triggers": "external"}]}})";
  }
  /// One report per state letter: S safe, C caution, U unsafe, F fault; W appended: warning on.
  void write_reports(const std::vector<std::string>& states) {
    std::ofstream file(folder_ / "reports.csv");
    file << "frame,tick,sensor_ns,stamp_ns,state,early_warning,margin,value,risk,faults,rollout_steps,latency_us\n";
    for (std::size_t i = 0; i < states.size(); ++i) {
      const char kind = states[i][0];
      const char* state = kind == 'S' ? "SAFE" : kind == 'C' ? "CAUTION" : kind == 'U' ? "UNSAFE" : "FAULT";
      const bool warning = states[i].size() > 1;
      file << i << "," << i + 1 << ",0,0," << state << "," << (warning ? 1 : 0) << ",0.5,0.5,0,0,30,1000\n";
    }
  }
  /// One row per teacher answer: 1 unsafe, 0 safe, empty unlabelled.
  void write_labels(const std::vector<std::string>& teacher) {
    std::ofstream file(folder_ / "labels.csv");
    file << "frame,t_s,gt_unsafe,teacher_unsafe,teacher_conf,key_frame\n";
    for (std::size_t i = 0; i < teacher.size(); ++i) {
      file << i << "," << i * 0.1 << ",," << teacher[i] << "," << (teacher[i].empty() ? "" : "0.9") << ",0\n";
    }
  }

  fs::path spool_, folder_;
};

TEST_F(RecordingScoreTest, TheRecordedStateAgainstTheTeacherWithoutTheFaultFrames) {
  write_meta("lsred", 8);
  //                 0    1     2    3    4    5    6    7
  write_reports({"S", "SW", "C", "U", "U", "F", "S", "U"});
  write_labels({"0", "1", "", "1", "0", "1", "1", "1"});
  const RecordingScore score = score_recording(folder_.string());
  EXPECT_EQ(score.triggers, "unsafe,external");
  EXPECT_EQ(score.frames, 8);
  EXPECT_EQ(score.fault_frames, 1);     // frame 5
  EXPECT_EQ(score.labelled_frames, 6);  // 0, 1, 3, 4, 6, 7
  EXPECT_EQ(score.teacher_unsafe, 4);   // 1, 3, 6, 7
  EXPECT_EQ(score.agree, 3);            // 0, 3, 7
  EXPECT_EQ(score.missed, 2);           // 1, 6
  EXPECT_EQ(score.extra, 1);            // 4
  EXPECT_EQ(score.warned, 1);
  const std::string markdown = recordings_markdown({score});
  EXPECT_NE(markdown.find("| 8 | 1 | 6 | 50.0 % | 4 | 2 | 1 | 1 |"), std::string::npos) << markdown;
  EXPECT_NE(markdown.find("no ground truth"), std::string::npos);
}

TEST_F(RecordingScoreTest, UnlabelledRecordingsScoreFramesOnly) {
  write_meta("lsred", 3);
  write_reports({"S", "U", "F"});
  const RecordingScore score = score_recording(folder_.string());
  EXPECT_EQ(score.labelled_frames, 0);
  EXPECT_NE(recordings_markdown({score}).find("No recording is labelled yet"), std::string::npos);
}

TEST_F(RecordingScoreTest, OtherClipsAndDisagreeingFilesAreRefusedByName) {
  write_meta("a fleet logger", 3);
  write_reports({"S", "S", "S"});
  EXPECT_THROW(
      {
        try {
          (void)score_recording(folder_.string());
        } catch (const std::runtime_error& error) {
          EXPECT_NE(std::string(error.what()).find("not one of lsred's recordings"), std::string::npos);
          throw;
        }
      },
      std::runtime_error);
  write_meta("lsred", 4);
  try {
    (void)score_recording(folder_.string());
    FAIL() << "three reports for four frames";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("reports.csv: 3 reports, but meta.json has 4 frames"), std::string::npos)
        << error.what();
  }
  write_reports({"S", "S", "S", "S"});
  {
    std::ofstream file(folder_ / "reports.csv", std::ios::app);  // a fifth report, with a state lsred never writes
    file << "4,5,0,0,MAYBE,0,0.5,0.5,0,0,30,1000\n";
  }
  write_meta("lsred", 5);
  try {
    (void)score_recording(folder_.string());
    FAIL() << "an unknown state";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("reports.csv:6: state \"MAYBE\" unknown"), std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace lsre::eval
