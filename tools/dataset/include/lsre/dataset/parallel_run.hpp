// run_in_parallel: the one worker pool of the tools. Writing a dataset's
// clips, labelling them, caching their frames for training and evaluating
// them are each "every clip once, on N threads, with a progress line": each
// thread builds its own worker (an evaluator, an HTTP client: state that is
// not shared), takes the next clip not yet taken until none is left, and the
// first failure stops the hand-out and reaches the caller.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>

namespace lsre::dataset {

/// Does item `index`; may throw.
using ParallelItem = std::function<void(std::size_t index)>;
/// Builds the worker of thread `worker` (0 .. threads - 1), on that thread; may throw.
using MakeParallelWorker = std::function<ParallelItem(std::size_t worker)>;

struct ParallelRun {
  int threads = 1;  ///< at least one thread runs, and never more than there are items
  /// Called on the calling thread about every 200 ms while the threads run,
  /// with the number of items done so far (not thread-safe: needs no lock).
  std::function<void(std::size_t items_done)> on_progress;
  /// When set (by a signal handler, say), no further item is started.
  const std::atomic<bool>* stop_requested = nullptr;
};

/// Runs every index in [0, count) once through a worker of `make_worker`
/// (none is built when count is 0).
/// Returns when every thread has finished. The first exception thrown by
/// make_worker or an item stops the hand-out of further items (items already
/// started finish) and is rethrown here.
void run_in_parallel(std::size_t count, const ParallelRun& run, const MakeParallelWorker& make_worker);

}  // namespace lsre::dataset
