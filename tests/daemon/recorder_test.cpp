// lsred's recorder in the daemon's real wiring: lockstep replays with scripted
// recording requests (what SIGUSR1 and the DDS topic make) and real faults
// write clips whose frames are the replayed clip's, byte for byte, with the
// CAN frames and reports of their window (ending before an image of another
// size); the spool keeps within its limit,
// oldest first; a full disk (a small tmpfs) drops recordings, leaves no
// partial folder and loses no tick; and in real time a writer stalled for
// seconds delays no tick.
#include <gtest/gtest.h>
#include <sys/mount.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "lsre/daemon/daemon.hpp"
#include "lsre/daemon/daemon_config.hpp"
#include "lsre/daemon/fault_flags.hpp"
#include "lsre/hal/candump_log.hpp"
#include "test_clip.hpp"

namespace lsre::daemon {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kTickNs = 100'000'000;

/// Only scripted requests, unless a test turns a trigger on: 1 s before and 0.5 s after.
std::string recorder_table(const std::string& spool, bool on_fault = false) {
  return "[recorder]\nenabled = true\nspool = \"" + spool +
         "\"\nbefore_s = 1.0\nafter_s = 0.5\non_unsafe = false\ncaution_s = 0\ndisagreement_s = 0\nnear_zero_s = 0\n"
         "on_fault = " +
         (on_fault ? "true" : "false") + "\n";
}

std::vector<fs::path> recordings_in(const fs::path& spool) {
  std::vector<fs::path> found;
  if (!fs::exists(spool)) return found;
  for (const fs::directory_entry& entry : fs::directory_iterator(spool)) found.push_back(entry.path());
  std::sort(found.begin(), found.end());
  return found;
}

std::uint64_t folder_bytes(const fs::path& folder) {
  std::uint64_t total = 0;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(folder)) {
    if (entry.is_regular_file()) total += entry.file_size();
  }
  return total;
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream file(path);
  return nlohmann::json::parse(file);
}

std::vector<std::string> lines_of(const fs::path& path) {
  std::ifstream file(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(file, line);) lines.push_back(line);
  return lines;
}

class Recording : public ::testing::Test {
 protected:
  void prepare(const test::TestClipOptions& clip_options, const std::string& recorder) {
    folder_ = test::fresh_test_folder(::testing::UnitTest::GetInstance()->current_test_info()->name());
    clip_ = folder_ + "/clip";
    spool_ = folder_ + "/spool";
    test::write_test_clip(clip_, clip_options);
    test::write_test_model(folder_ + "/model.safetensors");
    test::write_test_config(folder_ + "/lsred.toml", clip_, folder_ + "/model.safetensors", recorder);
    config_ = load_daemon_config(folder_ + "/lsred.toml");
    options_.lockstep = true;
    options_.publish_dds = false;
    options_.on_report = [this](const TickReport& report) {
      const std::lock_guard<std::mutex> lock(mutex_);
      if ((report.faults & kFaultNotRunning) == 0) reports_.push_back(report);
    };
  }
  void TearDown() override {
    if (mounted_) umount2(spool_.c_str(), MNT_DETACH);
    fs::remove_all(folder_);
  }

  /// Lockstep over the clip; the daemon's recording counters.
  std::pair<std::uint64_t, std::uint64_t> run_lockstep() {
    Daemon daemon(config_, options_);
    daemon.run_lockstep();
    return {daemon.recordings_written(), daemon.recordings_dropped()};
  }

  std::string folder_, clip_, spool_;
  bool mounted_ = false;
  DaemonConfig config_;
  DaemonOptions options_;
  std::mutex mutex_;
  std::vector<TickReport> reports_;
};

TEST_F(Recording, ScriptedRequestsWriteTheirWindowsWithTheClipsFramesByteForByte) {
  prepare({.frames = 80}, recorder_table("spool"));
  options_.record_requests_at = {20, 60};
  const auto [written, dropped] = run_lockstep();
  EXPECT_EQ(written, 2U);
  EXPECT_EQ(dropped, 0U);
  const std::vector<fs::path> recordings = recordings_in(spool_);
  ASSERT_EQ(recordings.size(), 2U);
  EXPECT_TRUE(recordings[0].filename().string().ends_with("-tick00000020-external")) << recordings[0];
  EXPECT_TRUE(recordings[1].filename().string().ends_with("-tick00000060-external")) << recordings[1];
  ASSERT_EQ(reports_.size(), 80U);

  // 1 s before tick 20 and 0.5 s after: ticks 10..25, clip frames 9..24.
  const fs::path recording = recordings[0];
  const nlohmann::json meta = read_json(recording / "meta.json");
  EXPECT_EQ(meta["source"], "lsred");
  EXPECT_EQ(meta["category"], "unknown");
  EXPECT_FALSE(meta.contains("events")) << "a recording has no ground truth";
  EXPECT_EQ(meta["frames"], 16);
  EXPECT_EQ(meta["recording"]["first_tick"], 10);
  EXPECT_EQ(meta["recording"]["last_tick"], 25);
  ASSERT_EQ(meta["recording"]["triggers"].size(), 1U);
  EXPECT_EQ(meta["recording"]["triggers"][0]["tick"], 20);
  EXPECT_EQ(meta["recording"]["triggers"][0]["triggers"], "external");
  const std::int64_t clip_start = 1'700'000'000'000'000'000LL;  // test_clip's CAN clock at frame 0
  EXPECT_EQ(meta["can_log_start_ns"].get<std::int64_t>(), clip_start + 9 * kTickNs);
  for (const char* view : {"front", "left", "right", "rear"}) {
    EXPECT_EQ(std::distance(fs::directory_iterator(recording / "cam" / view), fs::directory_iterator{}), 16);
    for (int frame = 0; frame < 16; ++frame) {
      char recorded[16], original[16];
      std::snprintf(recorded, sizeof recorded, "%06d.png", frame);
      std::snprintf(original, sizeof original, "%06d.png", frame + 9);
      const cv::Mat kept = cv::imread((recording / "cam" / view / recorded).string(), cv::IMREAD_UNCHANGED);
      const cv::Mat seen = cv::imread(clip_ + "/cam/" + view + "/" + original, cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(kept.empty()) << view << " " << recorded;
      ASSERT_EQ(kept.size(), seen.size());
      ASSERT_EQ(kept.type(), seen.type());
      EXPECT_EQ(cv::norm(kept, seen, cv::NORM_INF), 0.0) << view << " frame " << frame << " differs from the clip's";
    }
  }
  // The reports of those ticks, as published.
  const std::vector<std::string> rows = lines_of(recording / "reports.csv");
  ASSERT_EQ(rows.size(), 17U);
  for (int frame = 0; frame < 16; ++frame) {
    const TickReport& published = reports_[static_cast<std::size_t>(frame + 9)];
    char expected[64];
    std::snprintf(expected, sizeof expected, "%d,%llu,", frame, static_cast<unsigned long long>(published.tick));
    EXPECT_TRUE(rows[static_cast<std::size_t>(frame + 1)].starts_with(expected))
        << rows[static_cast<std::size_t>(frame + 1)];
    char margin[32];
    std::snprintf(margin, sizeof margin, ",%.9g,", static_cast<double>(published.margin));
    EXPECT_NE(rows[static_cast<std::size_t>(frame + 1)].find(margin), std::string::npos) << "tick " << published.tick;
  }
  // The clip's CAN frames from 1 s before the first frame to the last one, unchanged.
  const auto frames_of = [](const std::string& log, std::int64_t from, std::int64_t to) {
    std::vector<hal::CanFrame> frames;
    hal::CandumpLogReader reader(log);
    for (hal::CandumpRecord record; reader.next(record);) {
      if (record.frame.timestamp_ns >= from && record.frame.timestamp_ns <= to) frames.push_back(record.frame);
    }
    EXPECT_TRUE(reader.skipped().empty()) << log;
    return frames;
  };
  const std::vector<hal::CanFrame> expected =
      frames_of(clip_ + "/can.log", clip_start + 9 * kTickNs - 1'000'000'000, clip_start + 24 * kTickNs);
  const std::vector<hal::CanFrame> recorded = frames_of((recording / "can.log").string(), 0, INT64_MAX);
  ASSERT_FALSE(expected.empty());
  ASSERT_EQ(recorded.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(recorded[i].id, expected[i].id);
    EXPECT_EQ(recorded[i].timestamp_ns, expected[i].timestamp_ns);
    ASSERT_EQ(recorded[i].length, expected[i].length);
    EXPECT_TRUE(
        std::equal(expected[i].data.begin(), expected[i].data.begin() + expected[i].length, recorded[i].data.begin()))
        << "CAN frame " << i;
  }
}

TEST_F(Recording, ARequestInsideAnOpenWindowJoinsIt) {
  prepare({.frames = 40}, recorder_table("spool"));
  options_.record_requests_at = {20, 23};
  const auto [written, dropped] = run_lockstep();
  EXPECT_EQ(written, 1U);
  const std::vector<fs::path> recordings = recordings_in(spool_);
  ASSERT_EQ(recordings.size(), 1U);
  const nlohmann::json meta = read_json(recordings[0] / "meta.json");
  EXPECT_EQ(meta["recording"]["last_tick"], 25) << "the first request's window";
  ASSERT_EQ(meta["recording"]["triggers"].size(), 2U);
  EXPECT_EQ(meta["recording"]["triggers"][1]["tick"], 23);
}

TEST_F(Recording, AFrozenCameraFaultIsRecordedWithTheFaultReports) {
  prepare({.frames = 60, .frozen_from = 30}, recorder_table("spool", /*on_fault=*/true));
  const auto [written, dropped] = run_lockstep();
  EXPECT_EQ(written, 1U);
  const std::vector<fs::path> recordings = recordings_in(spool_);
  ASSERT_EQ(recordings.size(), 1U);
  EXPECT_TRUE(recordings[0].filename().string().ends_with("-fault")) << recordings[0];
  const std::vector<std::string> rows = lines_of(recordings[0] / "reports.csv");
  const auto faults = std::count_if(rows.begin(), rows.end(),
                                    [](const std::string& row) { return row.find(",FAULT,") != std::string::npos; });
  EXPECT_GE(faults, 6) << "the trigger tick and the 0.5 s after it";
  EXPECT_LT(faults, static_cast<long>(rows.size()) - 1) << "and the sound ticks before it";
}

TEST_F(Recording, AnImageOfAnotherSizeEndsTheRecordingBeforeIt) {
  // Frame 22 of the front camera is a quarter of the size: tick 23 has no usable front image.
  prepare({.frames = 40, .small_front_frame = 22}, recorder_table("spool"));
  options_.record_requests_at = {20};
  const auto [written, dropped] = run_lockstep();
  EXPECT_EQ(written, 1U);
  EXPECT_EQ(dropped, 0U);
  const std::vector<fs::path> recordings = recordings_in(spool_);
  ASSERT_EQ(recordings.size(), 1U);
  const nlohmann::json meta = read_json(recordings[0] / "meta.json");
  EXPECT_EQ(meta["recording"]["first_tick"], 10);
  EXPECT_EQ(meta["recording"]["last_tick"], 22) << "the window would end at 25";
  EXPECT_EQ(meta["frames"], 13);
}

TEST_F(Recording, TheSpoolKeepsWithinItsLimitOldestFirst) {
  prepare({.frames = 80}, recorder_table("spool"));
  options_.record_requests_at = {15, 40, 65};
  run_lockstep();
  const std::vector<fs::path> all = recordings_in(spool_);
  ASSERT_EQ(all.size(), 3U);
  const std::uint64_t largest = std::max({folder_bytes(all[0]), folder_bytes(all[1]), folder_bytes(all[2])});

  // Room for one and a half recordings: each new one pushes the older out.
  fs::remove_all(spool_);
  reports_.clear();
  config_.recorder.spool_limit_bytes = largest * 3 / 2;
  const auto [written, dropped] = run_lockstep();
  EXPECT_EQ(written, 3U);
  EXPECT_EQ(dropped, 0U);
  std::vector<fs::path> kept = recordings_in(spool_);
  ASSERT_EQ(kept.size(), 1U);
  EXPECT_TRUE(kept[0].filename().string().ends_with("-tick00000065-external"));

  // Room for none: each is written, found too large, removed and counted as dropped.
  fs::remove_all(spool_);
  config_.recorder.spool_limit_bytes = largest / 2;
  const auto [none_written, all_dropped] = run_lockstep();
  EXPECT_EQ(none_written, 0U);
  EXPECT_EQ(all_dropped, 3U);
  EXPECT_TRUE(recordings_in(spool_).empty());
}

TEST_F(Recording, AFullDiskDropsRecordingsLeavesNoPartialFolderAndLosesNoTick) {
  prepare({.frames = 80}, recorder_table("spool"));
  fs::create_directories(spool_);
  if (mount("tmpfs", spool_.c_str(), "tmpfs", 0, "size=48k") != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs here (needs root): " << std::strerror(errno);
  }
  mounted_ = true;
  options_.record_requests_at = {20, 60};
  const auto [written, dropped] = run_lockstep();
  EXPECT_EQ(written, 0U);
  EXPECT_EQ(dropped, 2U);
  EXPECT_TRUE(recordings_in(spool_).empty()) << "no partial recording is left behind";
  ASSERT_EQ(reports_.size(), 80U);
  for (std::size_t i = 0; i < reports_.size(); ++i) EXPECT_EQ(reports_[i].tick, i + 1);
}

TEST_F(Recording, InRealTimeAWriterStalledForSecondsDelaysNoTick) {
  prepare({.frames = 80}, recorder_table("spool"));
  options_.lockstep = false;
  options_.inject_recorder_stall_ns = 2'000'000'000;
  Daemon daemon(config_, options_);
  std::thread runner([&daemon] { daemon.run(); });
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  daemon.request_recording();                                    // as SIGUSR1 does
  std::this_thread::sleep_for(std::chrono::milliseconds(3500));  // the window closes after 0.5 s; the write stalls 2 s
  daemon.request_stop();
  runner.join();
  EXPECT_EQ(daemon.recordings_written(), 1U);
  EXPECT_EQ(daemon.reports_dropped(), 0U);
  const std::lock_guard<std::mutex> lock(mutex_);
  ASSERT_GE(reports_.size(), 40U) << "about 50 ticks in 5 s";
  for (std::size_t i = 0; i < reports_.size(); ++i) ASSERT_EQ(reports_[i].tick, i + 1) << "a tick was lost";
  const std::vector<fs::path> recordings = recordings_in(spool_);
  ASSERT_EQ(recordings.size(), 1U);
  EXPECT_EQ(read_json(recordings[0] / "meta.json")["frames"], 16);
}

}  // namespace
}  // namespace lsre::daemon
