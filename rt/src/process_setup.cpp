// Process and thread set-up (see process_setup.hpp).
#include "lsre/rt/process_setup.hpp"

#include <alloca.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>

namespace lsre::rt::setup {
namespace {

constexpr int kCapIpcLock = 14;
constexpr int kCapSysNice = 23;

/// Whether the effective capability set holds `capability` (read from
/// /proc/self/status, so no libcap is needed).
bool has_capability(int capability) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("CapEff:", 0) == 0) {
      const unsigned long long mask = std::strtoull(line.c_str() + 7, nullptr, 16);
      return (mask >> capability) & 1ULL;
    }
  }
  return false;
}

std::string who_am_i() {
  return geteuid() == 0 ? std::string("running as root") : "running as uid " + std::to_string(geteuid());
}

SetupStep succeeded(std::string name, std::string detail) { return {std::move(name), true, std::move(detail)}; }
SetupStep failed(std::string name, std::string detail) { return {std::move(name), false, std::move(detail)}; }

std::string memlock_hint() {
  rlimit limit{};
  getrlimit(RLIMIT_MEMLOCK, &limit);
  const std::string soft = limit.rlim_cur == RLIM_INFINITY ? "unlimited" : std::to_string(limit.rlim_cur) + " bytes";
  return "needs CAP_IPC_LOCK (" + std::string(has_capability(kCapIpcLock) ? "present" : "absent") + ", " + who_am_i() +
         ") or a larger RLIMIT_MEMLOCK (now " + soft + "; LimitMEMLOCK=infinity in the unit)";
}

std::string rtprio_hint(int priority) {
  rlimit limit{};
  getrlimit(RLIMIT_RTPRIO, &limit);
  return "needs CAP_SYS_NICE (" + std::string(has_capability(kCapSysNice) ? "present" : "absent") + ", " + who_am_i() +
         ") or RLIMIT_RTPRIO >= " + std::to_string(priority) + " (now " + std::to_string(limit.rlim_cur) +
         "; LimitRTPRIO= in the unit); in a container the runtime may forbid it";
}

}  // namespace

SetupStep lock_memory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return succeeded("lock memory", "mlockall(MCL_CURRENT|MCL_FUTURE)");
  const int error = errno;
  std::string detail = std::string("mlockall failed: ") + std::strerror(error);
  if (error == EPERM || error == ENOMEM) detail += "; " + memlock_hint();
  return failed("lock memory", detail);
}

SetupStep keep_heap() {
  const bool trim_off = mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max()) == 1;
  const bool mmap_off = mallopt(M_MMAP_MAX, 0) == 1;
  // One arena for all threads: otherwise a thread's first malloc opens a new,
  // unfaulted arena and the pre-faulted reserve of the main arena is no help.
  const bool one_arena = mallopt(M_ARENA_MAX, 1) == 1;
  if (trim_off && mmap_off && one_arena) {
    return succeeded("keep heap", "M_TRIM_THRESHOLD=max, M_MMAP_MAX=0, M_ARENA_MAX=1");
  }
  return failed("keep heap", std::string("mallopt refused") + (trim_off ? "" : " M_TRIM_THRESHOLD") +
                                 (mmap_off ? "" : " M_MMAP_MAX") + (one_arena ? "" : " M_ARENA_MAX"));
}

// Not inlined, so the compiler cannot drop the touched array as unused.
__attribute__((noinline)) SetupStep prefault_stack(std::size_t bytes) {
  // What is left of the calling thread's stack below this frame (stacks grow
  // down): the pthread attribute gives the stack's lowest address.
  pthread_attr_t attributes;
  void* stack_lowest = nullptr;
  std::size_t stack_size = 0;
  if (pthread_getattr_np(pthread_self(), &attributes) == 0) {
    pthread_attr_getstack(&attributes, &stack_lowest, &stack_size);
    pthread_attr_destroy(&attributes);
  }
  const auto frame = reinterpret_cast<std::uintptr_t>(__builtin_frame_address(0));
  const auto lowest = reinterpret_cast<std::uintptr_t>(stack_lowest);
  const std::size_t remaining = frame > lowest ? frame - lowest : 0;
  constexpr std::size_t kHeadroom = 64 * 1024;  // for the calls made below this frame later
  if (remaining < kHeadroom || bytes > remaining - kHeadroom) {
    return failed("pre-fault stack", std::to_string(bytes) + " bytes requested, " + std::to_string(remaining) +
                                         " bytes of stack are left below this frame (64 KiB kept as headroom; "
                                         "ulimit -s sets the main thread's stack)");
  }
  volatile unsigned char* stack = static_cast<volatile unsigned char*>(alloca(bytes));
  const long page = sysconf(_SC_PAGESIZE);
  for (std::size_t offset = 0; offset < bytes; offset += static_cast<std::size_t>(page)) stack[offset] = 0;
  return succeeded("pre-fault stack", std::to_string(bytes) + " bytes");
}

SetupStep reserve_heap(std::size_t bytes) {
  auto* block = static_cast<volatile unsigned char*>(std::malloc(bytes));
  if (block == nullptr) return failed("reserve heap", "malloc(" + std::to_string(bytes) + ") failed");
  const long page = sysconf(_SC_PAGESIZE);
  for (std::size_t offset = 0; offset < bytes; offset += static_cast<std::size_t>(page)) block[offset] = 0;
  std::free(const_cast<unsigned char*>(block));
  return succeeded("reserve heap", std::to_string(bytes) + " bytes faulted in and kept");
}

SetupStep set_fifo_priority(int priority) {
  const std::string name = "SCHED_FIFO priority " + std::to_string(priority);
  const int lowest = sched_get_priority_min(SCHED_FIFO);
  const int highest = sched_get_priority_max(SCHED_FIFO);
  if (priority < lowest || priority > highest) {
    return failed(name, "priority out of range " + std::to_string(lowest) + ".." + std::to_string(highest));
  }
  sched_param parameters{};
  parameters.sched_priority = priority;
  const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &parameters);
  if (error == 0) return succeeded(name, "set for this thread");
  std::string detail = std::string("pthread_setschedparam failed: ") + std::strerror(error);
  if (error == EPERM) detail += "; " + rtprio_hint(priority);
  return failed(name, detail);
}

SetupStep set_timer_slack(std::int64_t slack_ns) {
  const std::string name = "timer slack " + std::to_string(slack_ns) + " ns";
  if (slack_ns <= 0) return failed(name, "the slack must be at least 1 ns");
  if (prctl(PR_SET_TIMERSLACK, static_cast<unsigned long>(slack_ns), 0, 0, 0) != 0) {
    return failed(name, std::string("prctl(PR_SET_TIMERSLACK) failed: ") + std::strerror(errno));
  }
  return succeeded(name, "set for this thread");
}

SetupStep set_cpu_affinity(std::span<const int> cpus) {
  std::string list;
  for (int cpu : cpus) {
    if (!list.empty()) list += ',';
    list += std::to_string(cpu);  // appended, not "," + string: GCC 12 at -O3 misreads that as an overlapping copy
  }
  const std::string name = "CPU affinity {" + list + "}";
  if (cpus.empty()) return failed(name, "no CPU given");
  const long online = sysconf(_SC_NPROCESSORS_CONF);
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int cpu : cpus) {
    if (cpu < 0 || cpu >= CPU_SETSIZE || cpu >= online) {
      return failed(name, "CPU " + std::to_string(cpu) + " does not exist (this machine has " + std::to_string(online) +
                              ": 0.." + std::to_string(online - 1) + ")");
    }
    CPU_SET(cpu, &set);
  }
  const int error = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  if (error == 0) return succeeded(name, "set for this thread");
  std::string detail = std::string("pthread_setaffinity_np failed: ") + std::strerror(error);
  if (error == EINVAL) detail += "; the CPUs may be outside this process's cpuset (taskset, cgroup)";
  return failed(name, detail);
}

std::vector<SetupStep> prepare_process(const ProcessSetupConfig& config) {
  std::vector<SetupStep> steps;
  steps.push_back(keep_heap());
  if (config.lock_memory) steps.push_back(lock_memory());
  if (config.stack_prefault_bytes > 0) steps.push_back(prefault_stack(config.stack_prefault_bytes));
  if (config.heap_reserve_bytes > 0) steps.push_back(reserve_heap(config.heap_reserve_bytes));
  return steps;
}

std::vector<SetupStep> configure_current_thread(const ThreadSetupConfig& config) {
  std::vector<SetupStep> steps;
  if (config.fifo_priority != 0) steps.push_back(set_fifo_priority(config.fifo_priority));
  if (config.timer_slack_ns != 0) steps.push_back(set_timer_slack(config.timer_slack_ns));
  if (!config.cpus.empty()) steps.push_back(set_cpu_affinity(config.cpus));
  return steps;
}

}  // namespace lsre::rt::setup
