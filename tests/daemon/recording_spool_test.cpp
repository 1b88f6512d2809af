// RecordingSpool on real folders: partial recordings a crash left are removed
// at start-up, a commit is a rename, the oldest recordings go first when the
// spool is over its limit, the newest last; names sort by time.
#include "lsre/daemon/recording_spool.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "lsre/daemon/recording_triggers.hpp"

namespace lsre::daemon {
namespace {

namespace fs = std::filesystem;

class Spool : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::path(testing::TempDir()) / ("lsre_spool_" + std::to_string(getpid()) + "_" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(folder_);
  }
  void TearDown() override { fs::remove_all(folder_); }

  /// A recording folder of `bytes` bytes, committed through the spool.
  void add(const RecordingSpool& spool, const std::string& name, std::size_t bytes) {
    fs::create_directories(spool.partial_path(name) / "cam" / "front");
    std::ofstream(spool.partial_path(name) / "cam" / "front" / "000000.png") << std::string(bytes, 'x');
    spool.commit(name);
  }

  fs::path folder_;
};

TEST_F(Spool, PartialRecordingsAreRemovedAtStartUpAndCommitIsARename) {
  fs::create_directories(folder_ / ".partial-20261221T000000.000Z-tick00000001-unsafe" / "cam");
  fs::create_directories(folder_ / "20261221T000000.000Z-tick00000002-fault");
  const RecordingSpool spool(folder_, 1 << 20);
  EXPECT_FALSE(fs::exists(folder_ / ".partial-20261221T000000.000Z-tick00000001-unsafe"));
  EXPECT_TRUE(fs::exists(folder_ / "20261221T000000.000Z-tick00000002-fault")) << "committed ones stay";
  add(spool, "b", 100);
  EXPECT_TRUE(fs::exists(folder_ / "b" / "cam" / "front" / "000000.png"));
  EXPECT_FALSE(fs::exists(spool.partial_path("b")));
  EXPECT_EQ(spool.bytes(), 100U);
}

TEST_F(Spool, OverItsLimitTheOldestGoFirstAndTheNewestLast) {
  const RecordingSpool spool(folder_, 2500);
  add(spool, "2026a", 1000);
  add(spool, "2026b", 1000);
  EXPECT_EQ(spool.keep_within_limit("2026b").older_deleted, 0U);
  add(spool, "2026c", 1000);
  const SpoolTrim trim = spool.keep_within_limit("2026c");
  EXPECT_EQ(trim.older_deleted, 1U);
  EXPECT_FALSE(trim.newest_deleted);
  EXPECT_FALSE(fs::exists(folder_ / "2026a"));
  EXPECT_TRUE(fs::exists(folder_ / "2026b"));
  add(spool, "2026d", 3000);  // alone over the limit: everything else goes, then it
  const SpoolTrim too_large = spool.keep_within_limit("2026d");
  EXPECT_EQ(too_large.older_deleted, 2U);
  EXPECT_TRUE(too_large.newest_deleted);
  EXPECT_EQ(spool.bytes(), 0U);
}

TEST_F(Spool, AFolderThatCannotBeCreatedIsRefusedByName) {
  fs::create_directories(folder_);
  std::ofstream(folder_ / "file") << "not a folder";
  try {
    const RecordingSpool spool(folder_ / "file" / "spool", 1 << 20);
    FAIL() << "accepted a spool below a file";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find((folder_ / "file" / "spool").string()), std::string::npos) << error.what();
  }
}

TEST_F(Spool, NamesSortByTimeThenTick) {
  const std::string early = recording_name(1'766'300'000'123'000'000LL, 7, kTriggerUnsafe);
  const std::string later = recording_name(1'766'300'001'000'000'000LL, 3, kTriggerFault | kTriggerExternal);
  EXPECT_EQ(early, "20251221T065320.123Z-tick00000007-unsafe");
  EXPECT_TRUE(later.ends_with("-tick00000003-fault+external"));
  EXPECT_LT(early, later);
}

}  // namespace
}  // namespace lsre::daemon
