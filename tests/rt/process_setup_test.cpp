// rt::setup: each step either works or says which right is missing; affinity
// really moves the thread; the heap reserve stays in the process.
#include "lsre/rt/process_setup.hpp"

#include <gtest/gtest.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>

namespace lsre::rt::setup {
namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitizerShadowMemory = true;
#else
constexpr bool kSanitizerShadowMemory = false;
#endif

TEST(ProcessSetup, LockMemoryWorksOrNamesTheMissingRight) {
  if (kSanitizerShadowMemory) {
    GTEST_SKIP() << "ASan/TSan map terabytes of shadow memory that mlockall would try to lock";
  }
  // In a child process, so the rest of the test binary stays unlocked.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const SetupStep step = lock_memory();
    const bool explained = step.ok || step.detail.find("CAP_IPC_LOCK") != std::string::npos;
    _exit(explained ? (step.ok ? 0 : 1) : 2);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_NE(WEXITSTATUS(status), 2) << "mlockall failed without naming CAP_IPC_LOCK";
}

TEST(ProcessSetup, FifoPriorityWorksOrNamesTheMissingRight) {
  std::thread([] {
    const SetupStep step = set_fifo_priority(10);
    if (step.ok) {
      int policy = 0;
      sched_param parameters{};
      ASSERT_EQ(pthread_getschedparam(pthread_self(), &policy, &parameters), 0);
      EXPECT_EQ(policy, SCHED_FIFO);
      EXPECT_EQ(parameters.sched_priority, 10);
    } else {
      EXPECT_NE(step.detail.find("CAP_SYS_NICE"), std::string::npos) << step.detail;
    }
  }).join();
}

TEST(ProcessSetup, FifoPriorityOutOfRangeIsRefused) {
  const SetupStep step = set_fifo_priority(100);
  EXPECT_FALSE(step.ok);
  EXPECT_NE(step.detail.find("out of range"), std::string::npos) << step.detail;
}

TEST(ProcessSetup, AffinityMovesTheThreadAndRejectsMissingCpus) {
  std::thread([] {
    const int cpus[] = {0};
    const SetupStep step = set_cpu_affinity(cpus);
    ASSERT_TRUE(step.ok) << step.detail;
    for (int i = 0; i < 100; ++i) EXPECT_EQ(sched_getcpu(), 0);
    const int missing[] = {4095};
    const SetupStep refused = set_cpu_affinity(missing);
    EXPECT_FALSE(refused.ok);
    EXPECT_NE(refused.detail.find("CPU 4095 does not exist"), std::string::npos) << refused.detail;
  }).join();
}

TEST(ProcessSetup, TimerSlackIsSetForThisThreadOnly) {
  std::thread([] {
    ASSERT_TRUE(set_timer_slack(1).ok);
    EXPECT_EQ(prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0), 1);
    EXPECT_FALSE(set_timer_slack(0).ok);
  }).join();
  EXPECT_NE(prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0), 1) << "another thread's slack must be untouched";
}

TEST(ProcessSetup, HeapReserveStaysInTheProcess) {
  if (kSanitizerShadowMemory) GTEST_SKIP() << "ASan/TSan replace glibc's malloc, which mallopt configures";
  // In a child: the heap settings are process-wide.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    constexpr std::size_t kReserve = 32 * 1024 * 1024;
    const bool kept = keep_heap().ok;
    const bool reserved = reserve_heap(kReserve).ok;
    const struct mallinfo2 info = mallinfo2();
    // Without keep_heap() the 32 MiB would be mmapped and unmapped on free,
    // or trimmed back: either way the arena would not hold it free.
    _exit(kept && reserved && info.fordblks >= kReserve ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

/// The measurement of the test below, in a process with no thread and no
/// malloc arena but the main one yet (as at the daemon's start): returns the
/// page faults a second thread takes for 1 MiB of mallocs after the reserve.
long faults_of_a_new_thread_after_reserving() {
  if (!keep_heap().ok || !reserve_heap(16 * 1024 * 1024).ok) return -1;
  long faults = -1;
  std::thread([&faults] {
    std::vector<void*> blocks(64);  // before measuring: its own pages fault
    rusage before{};
    getrusage(RUSAGE_THREAD, &before);
    for (void*& block : blocks) {
      block = std::malloc(16 * 1024);
      std::memset(block, 1, 16 * 1024);
    }
    rusage after{};
    getrusage(RUSAGE_THREAD, &after);
    for (void* block : blocks) std::free(block);
    faults = after.ru_minflt - before.ru_minflt;
  }).join();
  return faults;
}

TEST(ProcessSetup, HeapReserveServesOtherThreadsWithoutPageFaults) {
  if (kSanitizerShadowMemory) GTEST_SKIP() << "ASan/TSan replace glibc's malloc, which mallopt configures";
  if (std::getenv("LSRE_FRESH_PROCESS") != nullptr) {
    const long faults = faults_of_a_new_thread_after_reserving();
    std::printf("page faults in the new thread: %ld\n", faults);
    // Without one arena a new thread gets a fresh, unfaulted arena: about one
    // fault per 4 KiB page, 256 here.
    std::exit(faults >= 0 && faults < 8 ? 0 : 1);
  }
  // Earlier tests of this binary made threads and with them arenas, so the
  // check runs in a fresh copy of the binary.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    setenv("LSRE_FRESH_PROCESS", "1", 1);
    execl("/proc/self/exe", "rt_tests", "--gtest_filter=ProcessSetup.HeapReserveServesOtherThreadsWithoutPageFaults",
          static_cast<char*>(nullptr));
    _exit(2);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST(ProcessSetup, PrefaultStackRefusesMoreThanTheStackLimit) {
  EXPECT_TRUE(prefault_stack(256 * 1024).ok);
  const SetupStep step = prefault_stack(std::size_t{1} << 40);
  EXPECT_FALSE(step.ok);
  EXPECT_NE(step.detail.find("left below this frame"), std::string::npos) << step.detail;
}

/// Uses 512 KiB of stack, then asks for `bytes` more below it.
__attribute__((noinline)) bool prefault_from_deep_frame(std::size_t bytes) {
  volatile unsigned char deep[512 * 1024];
  deep[0] = 1;
  deep[sizeof(deep) - 1] = 1;
  return prefault_stack(bytes).ok && deep[0] == 1;
}

TEST(ProcessSetup, PrefaultStackCountsOnlyTheStackLeftBelowTheCaller) {
  // An 8 MiB thread, 512 KiB deep: 7.75 MiB fits in the whole stack less the
  // headroom, but not below the frame; it must be refused, not overflow.
  pthread_attr_t attributes;
  pthread_attr_init(&attributes);
  pthread_attr_setstacksize(&attributes, 8 * 1024 * 1024);
  pthread_t thread;
  static bool result = true;
  ASSERT_EQ(pthread_create(
                &thread, &attributes,
                [](void*) -> void* {
                  result = prefault_from_deep_frame(7936 * 1024);
                  return nullptr;
                },
                nullptr),
            0);
  pthread_join(thread, nullptr);
  pthread_attr_destroy(&attributes);
  EXPECT_FALSE(result);
}

TEST(ProcessSetup, PrepareProcessRunsEveryRequestedStep) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const auto steps =
        prepare_process({.lock_memory = false, .stack_prefault_bytes = 4096, .heap_reserve_bytes = 4096});
    _exit(steps.size() == 3 && steps[0].name == "keep heap" && steps[2].name == "reserve heap" ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

}  // namespace
}  // namespace lsre::rt::setup
