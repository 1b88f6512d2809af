// Process and thread set-up for real-time operation: lock memory, stop the heap
// from shrinking or mmapping, pre-fault the stack and a heap reserve, and give
// a thread SCHED_FIFO priority and a CPU set.
//
// Each step returns a SetupStep saying whether it worked and, if not, why in
// words a person can act on (which right is missing: root, CAP_IPC_LOCK,
// CAP_SYS_NICE, RLIMIT_RTPRIO). Nothing here decides what is fatal: the caller
// (the daemon, from its config) does.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace lsre::rt::setup {

struct SetupStep {
  std::string name;  ///< for example "lock memory"
  bool ok = false;
  std::string detail;  ///< what was done, or what failed and what would fix it
};

/// mlockall(MCL_CURRENT | MCL_FUTURE): no page of the process is ever swapped out.
SetupStep lock_memory();

/// mallopt: never return heap memory to the kernel (M_TRIM_THRESHOLD), never
/// serve allocations by mmap (M_MMAP_MAX = 0), and serve every thread from the
/// main arena (M_ARENA_MAX = 1), so memory freed after start-up is reused
/// without page faults, on any thread.
SetupStep keep_heap();

/// Touches `bytes` of the calling thread's stack, so later calls that deep do
/// not page-fault.
SetupStep prefault_stack(std::size_t bytes);

/// Allocates, touches and frees `bytes` of heap; with keep_heap() in force the
/// pages stay in the process, already faulted in.
SetupStep reserve_heap(std::size_t bytes);

/// SCHED_FIFO at `priority` (1..99) for the calling thread.
SetupStep set_fifo_priority(int priority);

/// Sets the calling thread's timer slack, the time the kernel may delay its
/// timed wake-ups to batch them (50 us by default for normal threads; 0 is
/// taken as "use the default", so 1 ns is the least).
SetupStep set_timer_slack(std::int64_t slack_ns);

/// Pins the calling thread to `cpus` (CPU numbers).
SetupStep set_cpu_affinity(std::span<const int> cpus);

struct ProcessSetupConfig {
  bool lock_memory = true;
  std::size_t stack_prefault_bytes = 2 * 1024 * 1024;  ///< far more than a tick uses: its deepest frames are kilobytes
  std::size_t heap_reserve_bytes = 64 * 1024 * 1024;
};

/// The process-wide steps in order: keep heap, lock memory, pre-fault stack,
/// reserve heap. All are attempted; each reports on its own.
std::vector<SetupStep> prepare_process(const ProcessSetupConfig& config);

struct ThreadSetupConfig {
  int fifo_priority = 0;            ///< 0: leave the scheduling policy alone
  std::vector<int> cpus;            ///< empty: leave the affinity alone
  std::int64_t timer_slack_ns = 1;  ///< 0: leave the timer slack alone
};

/// The per-thread steps for the calling thread.
std::vector<SetupStep> configure_current_thread(const ThreadSetupConfig& config);

}  // namespace lsre::rt::setup
