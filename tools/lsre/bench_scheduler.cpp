// `lsre bench scheduler` (see bench_scheduler.hpp).
#include "bench_scheduler.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "lsre/rt/monotonic_clock.hpp"
#include "lsre/rt/periodic_task.hpp"
#include "lsre/rt/process_setup.hpp"
#include "lsre/rt/watchdog.hpp"
#include "progress_line.hpp"

namespace lsre::tools {
namespace {

struct SchedulerBenchOptions {
  double period_ms = 100.0;
  double budget_ms = 0.0;  // 0: the whole period
  double seconds = 10.0;
  double work_ms = 1.0;
  int priority = 0;
  int cpu = -1;
  std::int64_t timer_slack_ns = 1;
  bool lock_memory = false;
  bool require_realtime = false;
  bool fail_on_miss = false;
};

constexpr int kExitDeadlineMissed = 1;
constexpr int kExitSetupFailed = 2;

std::int64_t milliseconds_to_ns(double milliseconds) {
  return static_cast<std::int64_t>(std::llround(milliseconds * 1e6));
}

bool print_steps(const std::vector<rt::setup::SetupStep>& steps) {
  bool all_ok = true;
  for (const auto& step : steps) {
    std::printf("  %-28s %-6s %s\n", step.name.c_str(), step.ok ? "ok" : "FAILED", step.detail.c_str());
    all_ok = all_ok && step.ok;
  }
  return all_ok;
}

void print_latency_row(const char* name, const rt::LatencyHistogram& histogram) {
  const rt::LatencySummary summary = histogram.summary();
  auto us = [](std::int64_t ns) { return static_cast<double>(ns) / 1e3; };
  std::printf("  %-14s %10.1f %10.1f %10.1f %10.1f\n", name, us(summary.median_ns), us(summary.p99_ns),
              us(summary.p999_ns), us(summary.max_ns));
}

void spin_until(std::int64_t until_ns) noexcept {
  while (rt::monotonic_now_ns() < until_ns) {
  }
}

int run(const SchedulerBenchOptions& options) {
  const double budget_ms = options.budget_ms > 0 ? options.budget_ms : options.period_ms;
  const rt::PeriodicTaskConfig task_config{milliseconds_to_ns(options.period_ms), milliseconds_to_ns(budget_ms)};
  const auto total_ticks =
      static_cast<std::uint64_t>(std::max(1.0, std::floor(options.seconds * 1000.0 / options.period_ms)));
  const std::int64_t work_ns = milliseconds_to_ns(options.work_ms);
  auto task = std::make_unique<rt::PeriodicTask>(task_config);

  std::printf("lsre bench scheduler: period %.1f ms, budget %.1f ms, work %.1f ms, %llu ticks (%.1f s)\n",
              options.period_ms, budget_ms, options.work_ms, static_cast<unsigned long long>(total_ticks),
              static_cast<double>(total_ticks) * options.period_ms / 1000.0);
  std::printf("process set-up:\n");
  bool setup_ok = print_steps(rt::setup::prepare_process({.lock_memory = options.lock_memory}));

  std::atomic<int> stalls{0};
  rt::Watchdog watchdog({.check_period_ns = task_config.period_ns / 4},
                        [&stalls](std::string_view, rt::WatchdogEvent event) {
                          if (event == rt::WatchdogEvent::stalled) stalls.fetch_add(1);
                        },
                        {});
  rt::Heartbeat& heartbeat = watchdog.register_task("tick", 3 * task_config.period_ns);

  // Threads are started before this thread turns real-time, so they do not
  // inherit its SCHED_FIFO priority or its CPU.
  std::atomic<bool> started{false};
  std::atomic<bool> finished{false};
  std::thread reporter([&] {
    while (!started.load() && !finished.load()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (!started.load()) return;
    ProgressLine progress("scheduler", static_cast<double>(total_ticks), "ticks");
    while (!finished.load()) {
      const auto counters = task->counters();
      progress.update(static_cast<double>(counters.ticks),
                      "misses " + std::to_string(counters.deadline_misses) + "  overruns " +
                          std::to_string(counters.overruns) + "  jitter p99 " +
                          std::to_string(task->start_jitter().quantile_ns(0.99) / 1000) + " us");
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    progress.finish("done");
  });
  watchdog.start();

  rt::setup::ThreadSetupConfig thread_config;
  thread_config.fifo_priority = options.priority;
  thread_config.timer_slack_ns = options.timer_slack_ns;
  if (options.cpu >= 0) thread_config.cpus = {options.cpu};
  std::printf("tick thread set-up:\n");
  setup_ok = print_steps(rt::setup::configure_current_thread(thread_config)) && setup_ok;
  std::fflush(stdout);

  if (!setup_ok && options.require_realtime) {
    finished.store(true);
    reporter.join();
    std::fprintf(stderr, "lsre bench scheduler: set-up failed and --require-realtime was given\n");
    return kExitSetupFailed;
  }

  started.store(true);
  task->run([&](const rt::Tick& tick) noexcept {
    spin_until(tick.start_ns + work_ns);
    heartbeat.beat();
    if (tick.index + 1 == total_ticks) task->request_stop();
  });
  watchdog.stop();  // first: the task has stopped beating on purpose
  finished.store(true);
  reporter.join();

  const rt::PeriodicTaskCounters counters = task->counters();
  std::printf("\n  %-14s %10s %10s %10s %10s   (microseconds)\n", "", "median", "p99", "p99.9", "max");
  print_latency_row("start jitter", task->start_jitter());
  print_latency_row("compute time", task->compute_time());
  std::printf("\n  ticks %llu, overruns %llu, deadline misses %llu, skipped releases %llu, watchdog stalls %d\n",
              static_cast<unsigned long long>(counters.ticks), static_cast<unsigned long long>(counters.overruns),
              static_cast<unsigned long long>(counters.deadline_misses),
              static_cast<unsigned long long>(counters.skipped_releases), stalls.load());
  return options.fail_on_miss && counters.deadline_misses > 0 ? kExitDeadlineMissed : 0;
}

}  // namespace

void add_bench_scheduler_command(CLI::App& bench, int& exit_code) {
  auto options = std::make_shared<SchedulerBenchOptions>();
  CLI::App* command = bench.add_subcommand("scheduler", "How well this machine holds the daemon's periodic deadline");
  command->add_option("--period-ms", options->period_ms, "Tick period")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option("--budget-ms", options->budget_ms, "Compute budget per tick (default: the period)")
      ->check(CLI::NonNegativeNumber);
  command->add_option("--seconds", options->seconds, "How long to run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option("--work-ms", options->work_ms, "Synthetic compute per tick (busy loop)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  command->add_option("--priority", options->priority, "SCHED_FIFO priority of the tick thread (0: none)")
      ->check(CLI::Range(0, 99));
  command->add_option("--cpu", options->cpu, "Pin the tick thread to this CPU (-1: no pinning)")->capture_default_str();
  command->add_option("--timer-slack-ns", options->timer_slack_ns, "Timer slack of the tick thread (0: kernel default)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  command->add_flag("--lock-memory", options->lock_memory, "mlockall before running, as lsred does");
  command->add_flag("--require-realtime", options->require_realtime, "Exit 2 when any set-up step fails");
  command->add_flag("--fail-on-miss", options->fail_on_miss, "Exit 1 when any deadline is missed");
  command->callback([options, &exit_code] {
    if (options->budget_ms > options->period_ms) {
      throw CLI::ValidationError("--budget-ms", "must not exceed --period-ms");
    }
    exit_code = run(*options);
  });
}

}  // namespace lsre::tools
