// run_in_parallel (see parallel_run.hpp).
#include "lsre/dataset/parallel_run.hpp"

#include <algorithm>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace lsre::dataset {

void run_in_parallel(std::size_t count, const ParallelRun& run, const MakeParallelWorker& make_worker) {
  if (count == 0) return;
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::atomic<std::size_t> running{0};
  std::atomic<bool> failed{false};
  std::mutex failure_mutex;
  std::exception_ptr failure;  // read only after the threads are joined
  const auto stopping = [&] {
    return failed.load() || (run.stop_requested != nullptr && run.stop_requested->load(std::memory_order_relaxed));
  };
  const auto thread_body = [&](std::size_t worker) {
    try {
      const ParallelItem item = make_worker(worker);
      for (std::size_t index = next++; index < count && !stopping(); index = next++) {
        item(index);
        ++done;
      }
    } catch (...) {
      const std::lock_guard lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      failed = true;
    }
    --running;
  };
  const std::size_t threads = std::min(static_cast<std::size_t>(std::max(run.threads, 1)), count);
  running = threads;
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (std::size_t worker = 0; worker < threads; ++worker) pool.emplace_back(thread_body, worker);
  while (running.load() > 0) {
    if (run.on_progress) run.on_progress(done.load());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  for (std::thread& thread : pool) thread.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace lsre::dataset
