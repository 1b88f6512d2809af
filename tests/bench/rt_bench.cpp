// Benchmarks of rt/: SpscRing throughput and round-trip latency (against
// boost::lockfree::spsc_queue when Boost is installed), and PeriodicTask
// wake-up jitter at 10 Hz and 1 kHz. Latencies are reported as median and
// p99 counters from a LatencyHistogram, not as Google Benchmark's mean.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>
#include <type_traits>

#include "lsre/rt/latency_histogram.hpp"
#include "lsre/rt/monotonic_clock.hpp"
#include "lsre/rt/periodic_task.hpp"
#include "lsre/rt/process_setup.hpp"
#include "lsre/rt/spsc_ring.hpp"

#ifdef LSRE_BENCH_WITH_BOOST
#include <boost/lockfree/spsc_queue.hpp>
#endif

namespace {

using namespace lsre::rt;

constexpr std::size_t kCapacity = 256;  // 16 KiB of 64-byte reports: fits in L1 on both cores

/// The size of a risk report the daemon hands to its publisher thread.
struct Report64 {
  std::uint64_t words[8];
};

template <typename T>
T make_item(std::uint64_t sequence) noexcept {
  if constexpr (std::is_same_v<T, std::uint64_t>) {
    return sequence;
  } else {
    T item;
    for (std::uint64_t i = 0; i < 8; ++i) item.words[i] = sequence + i;
    return item;
  }
}

template <typename T>
std::uint64_t checksum(const T& item) noexcept {
  if constexpr (std::is_same_v<T, std::uint64_t>) {
    return item;
  } else {
    std::uint64_t sum = 0;
    for (std::uint64_t i = 0; i < 8; ++i) sum += item.words[i] * (i + 1);
    return sum;
  }
}

template <typename T>
struct LsreRing {
  using Item = T;
  SpscRing<T, kCapacity> ring;
  bool push(const T& value) noexcept { return ring.try_push(value); }
  bool pop(T& value) noexcept { return ring.try_pop(value); }
};

#ifdef LSRE_BENCH_WITH_BOOST
template <typename T>
struct BoostRing {
  using Item = T;
  boost::lockfree::spsc_queue<T, boost::lockfree::capacity<kCapacity>> queue;
  bool push(const T& value) noexcept { return queue.push(value); }
  bool pop(T& value) noexcept { return queue.pop(value); }
};
#endif

/// Pins the calling thread to `cpu` when the machine has it; the two sides of
/// a queue benchmark then run on two different cores.
void pin_to(int cpu) {
  if (std::thread::hardware_concurrency() > static_cast<unsigned>(cpu)) {
    const int cpus[] = {cpu};
    (void)setup::set_cpu_affinity(cpus);
  }
}

template <typename Queue>
void spsc_throughput(benchmark::State& state) {
  using Item = typename Queue::Item;
  constexpr std::uint64_t kItems = 1 << 20;
  pin_to(0);
  for (auto _ : state) {
    auto queue = std::make_unique<Queue>();
    std::thread producer([&] {
      pin_to(1);
      for (std::uint64_t i = 0; i < kItems; ++i) {
        const Item item = make_item<Item>(i);
        while (!queue->push(item)) {
        }
      }
    });
    Item value{};
    std::uint64_t sum = 0;
    for (std::uint64_t received = 0; received < kItems;) {
      if (queue->pop(value)) {
        sum += checksum(value);
        ++received;
      }
    }
    producer.join();
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kItems));
}

/// Ping-pong through two queues; each iteration is one round trip, timed into
/// a histogram so the median and p99 can be reported.
template <typename Queue>
void spsc_round_trip(benchmark::State& state) {
  pin_to(0);
  auto ping = std::make_unique<Queue>();
  auto pong = std::make_unique<Queue>();
  auto histogram = std::make_unique<LatencyHistogram>();
  std::atomic<bool> stop{false};
  std::thread echo([&] {
    pin_to(1);
    std::uint64_t value = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      if (ping->pop(value)) {
        while (!pong->push(value)) {
        }
      }
    }
  });
  std::uint64_t sequence = 0;
  for (auto _ : state) {
    const std::int64_t sent = monotonic_now_ns();
    while (!ping->push(sequence)) {
    }
    std::uint64_t value = 0;
    while (!pong->pop(value)) {
    }
    histogram->record(monotonic_now_ns() - sent);
    ++sequence;
  }
  stop.store(true);
  echo.join();
  state.counters["median_ns"] = static_cast<double>(histogram->quantile_ns(0.5));
  state.counters["p99_ns"] = static_cast<double>(histogram->quantile_ns(0.99));
}

void periodic_task_jitter(benchmark::State& state) {
  const std::int64_t frequency_hz = state.range(0);
  const std::int64_t ticks = state.range(1);
  const std::int64_t timer_slack_ns = state.range(2);
  // In a thread of its own, so the timer slack does not stick to the
  // benchmark's main thread.
  std::thread([&] {
    if (timer_slack_ns > 0) (void)setup::set_timer_slack(timer_slack_ns);
    for (auto _ : state) {
      PeriodicTask task(
          {.period_ns = kNanosecondsPerSecond / frequency_hz, .budget_ns = kNanosecondsPerSecond / frequency_hz});
      task.run([&](const Tick& tick) noexcept {
        if (static_cast<std::int64_t>(tick.index) + 1 == ticks) task.request_stop();
      });
      const LatencySummary jitter = task.start_jitter().summary();
      state.counters["median_us"] = static_cast<double>(jitter.median_ns) / 1e3;
      state.counters["p99_us"] = static_cast<double>(jitter.p99_ns) / 1e3;
      state.counters["max_us"] = static_cast<double>(jitter.max_ns) / 1e3;
      state.counters["misses"] = static_cast<double>(task.counters().deadline_misses);
    }
  }).join();
}

// Throughput in 8-byte items is bimodal on most machines: when the consumer
// polls faster than the producer fills, both sides trade one cache line per
// item ("lock-step") and the queue's own cost disappears behind the
// interconnect; repetitions show which regime each run fell into.
BENCHMARK(spsc_throughput<LsreRing<std::uint64_t>>)
    ->Name("SpscRing/throughput/8B")
    ->UseRealTime()
    ->MinTime(0.5)
    ->Repetitions(3);
BENCHMARK(spsc_throughput<LsreRing<Report64>>)
    ->Name("SpscRing/throughput/64B")
    ->UseRealTime()
    ->MinTime(0.5)
    ->Repetitions(3);
BENCHMARK(spsc_round_trip<LsreRing<std::uint64_t>>)->Name("SpscRing/round_trip")->UseRealTime()->Iterations(200000);
#ifdef LSRE_BENCH_WITH_BOOST
BENCHMARK(spsc_throughput<BoostRing<std::uint64_t>>)
    ->Name("boost_spsc_queue/throughput/8B")
    ->UseRealTime()
    ->MinTime(0.5)
    ->Repetitions(3);
BENCHMARK(spsc_throughput<BoostRing<Report64>>)
    ->Name("boost_spsc_queue/throughput/64B")
    ->UseRealTime()
    ->MinTime(0.5)
    ->Repetitions(3);
BENCHMARK(spsc_round_trip<BoostRing<std::uint64_t>>)
    ->Name("boost_spsc_queue/round_trip")
    ->UseRealTime()
    ->Iterations(200000);
#endif
// {frequency in Hz, ticks, timer slack in ns (0: the kernel's default, 50 us)}:
// 10 s at 10 Hz, 5 s at 1 kHz, each with the default slack and with the 1 ns
// that rt::setup gives the tick thread.
BENCHMARK(periodic_task_jitter)
    ->Name("PeriodicTask/wakeup_jitter")
    ->ArgNames({"hz", "ticks", "slack_ns"})
    ->Args({10, 100, 0})
    ->Args({10, 100, 1})
    ->Args({1000, 5000, 0})
    ->Args({1000, 5000, 1})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
