// run_in_parallel, the tools' worker pool: every item exactly once, one
// worker built per thread on that thread, the first failure stops the
// hand-out and reaches the caller, a stop request starts no further item,
// and progress is reported on the calling thread.
#include "lsre/dataset/parallel_run.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace lsre::dataset {
namespace {

TEST(RunInParallel, DoesEveryItemOnceWithOneWorkerPerThread) {
  constexpr std::size_t kItems = 2000;
  std::vector<std::atomic<int>> times_done(kItems);
  std::mutex mutex;
  std::set<std::size_t> worker_ids;
  std::set<std::thread::id> worker_threads;
  std::vector<std::size_t> done_reports;
  const std::thread::id caller = std::this_thread::get_id();
  ParallelRun run;
  run.threads = 4;
  run.on_progress = [&](std::size_t done) {
    EXPECT_EQ(std::this_thread::get_id(), caller) << "progress comes on the calling thread";
    done_reports.push_back(done);
  };
  run_in_parallel(kItems, run, [&](std::size_t worker) -> ParallelItem {
    {
      const std::lock_guard lock(mutex);
      worker_ids.insert(worker);
      worker_threads.insert(std::this_thread::get_id());
    }
    EXPECT_NE(std::this_thread::get_id(), caller) << "a worker is built on its own thread";
    return [&, worker](std::size_t index) {
      ++times_done[index];
      if (index % 500 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(250));  // outlive a progress period
      EXPECT_LT(worker, 4U);
    };
  });
  for (std::size_t i = 0; i < kItems; ++i) ASSERT_EQ(times_done[i].load(), 1) << "item " << i;
  EXPECT_EQ(worker_ids, (std::set<std::size_t>{0, 1, 2, 3}));
  EXPECT_EQ(worker_threads.size(), 4U);
  ASSERT_FALSE(done_reports.empty());
  for (std::size_t i = 1; i < done_reports.size(); ++i) EXPECT_GE(done_reports[i], done_reports[i - 1]);
  EXPECT_LE(done_reports.back(), kItems);
}

TEST(RunInParallel, NeverBuildsMoreWorkersThanItemsAndNoneForNoItems) {
  std::atomic<int> built{0};
  const MakeParallelWorker make = [&](std::size_t) -> ParallelItem {
    ++built;
    return [](std::size_t) {};
  };
  run_in_parallel(0, {.threads = 8, .on_progress = {}, .stop_requested = nullptr}, make);
  EXPECT_EQ(built.load(), 0);
  run_in_parallel(3, {.threads = 8, .on_progress = {}, .stop_requested = nullptr}, make);
  EXPECT_EQ(built.load(), 3);
  built = 0;
  run_in_parallel(5, {.threads = 0, .on_progress = {}, .stop_requested = nullptr}, make);
  EXPECT_EQ(built.load(), 1) << "at least one thread runs";
}

TEST(RunInParallel, TheFirstFailureStopsTheHandOutAndReachesTheCaller) {
  std::vector<int> done;  // one thread: no lock needed
  try {
    run_in_parallel(100, {.threads = 1, .on_progress = {}, .stop_requested = nullptr},
                    [&](std::size_t) -> ParallelItem {
                      return [&](std::size_t index) {
                        if (index == 7) throw std::runtime_error("clip 7: cannot read the image");
                        done.push_back(static_cast<int>(index));
                      };
                    });
    FAIL() << "the item's exception must reach the caller";
  } catch (const std::runtime_error& error) {
    EXPECT_STREQ(error.what(), "clip 7: cannot read the image");
  }
  EXPECT_EQ(done, (std::vector<int>{0, 1, 2, 3, 4, 5, 6})) << "nothing after the failure";

  // A worker that cannot be built fails the run the same way, on any thread.
  EXPECT_THROW(run_in_parallel(10, {.threads = 3, .on_progress = {}, .stop_requested = nullptr},
                               [](std::size_t worker) -> ParallelItem {
                                 if (worker == 2) throw std::invalid_argument("no evaluator");
                                 return [](std::size_t) {};
                               }),
               std::invalid_argument);
}

TEST(RunInParallel, AStopRequestStartsNoFurtherItem) {
  std::atomic<bool> stop{false};
  std::atomic<int> done{0};
  run_in_parallel(1000, {.threads = 2, .on_progress = {}, .stop_requested = &stop}, [&](std::size_t) -> ParallelItem {
    return [&](std::size_t) {
      if (++done == 10) stop = true;
    };
  });
  EXPECT_GE(done.load(), 10);
  EXPECT_LE(done.load(), 11) << "each of the two threads finishes at most the item it had started";

  stop = true;
  done = 0;
  run_in_parallel(50, {.threads = 2, .on_progress = {}, .stop_requested = &stop},
                  [&](std::size_t) -> ParallelItem { return [&](std::size_t) { ++done; }; });
  EXPECT_EQ(done.load(), 0);
}

}  // namespace
}  // namespace lsre::dataset
