// SequenceLoader: batches of B sequences of T consecutive frames, sampled
// from the training clips of a FrameCache (with the actions and labels of
// the frames after each, for overshooting), assembled on a background thread
// so the training thread only computes. Batch i is drawn from a generator
// seeded with (seed, i): the same seed gives the same batches, and a resumed
// run continues with batch i without replaying the ones before.
#pragma once

#include <torch/torch.h>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "lsre/models/model_metadata.hpp"
#include "lsre/train/frame_cache.hpp"
#include "lsre/train/observed_labels.hpp"

namespace lsre::train {

struct SequenceBatch {
  torch::Tensor views;  ///< uint8 [T, B, frame bytes]: per frame V views of S x S x RGB
  torch::Tensor ego;    ///< float [T, B, ego_dim], normalised
  /// float [T + ahead, B, action_dim], normalised: a_t, the action applied since frame t - 1; past the clip's
  /// end, its last action.
  torch::Tensor action;
  /// float [T + ahead, B]: 1 where the training label (observed_labels.hpp) is unsafe, else 0
  torch::Tensor unsafe;
  /// float [T + ahead, B]: 1 where the frame has an observed label, 0 where it is unknown or past the clip's end
  torch::Tensor known;
};

/// Mean and standard deviation of the ego state and the action over the frames of `clips`.
models::Normalisation normalisation_of(const FrameCache& cache, const std::vector<std::size_t>& clips);

/// Ego and action tensors of frames [first, first + count) of the cache, normalised.
void normalised_ego_and_action(const CachedClip& clip, int first, int count, const models::Normalisation& normalisation,
                               float* ego_out, float* action_out);

class SequenceLoader {
 public:
  /// Samples from `clips` and `unlabelled_clips` (indices into cache.clips(), each at least `length` frames
  /// long; every frame of an unlabelled clip has an unknown label, whatever its labels.csv says); each
  /// sequence also carries the actions and labels of the `ahead` frames after it, which open-loop steps
  /// learn on.
  SequenceLoader(const FrameCache& cache, std::vector<std::size_t> clips,
                 const std::vector<std::size_t>& unlabelled_clips, const models::Normalisation& normalisation,
                 LabelReading labels, int batch, int length, int ahead, std::uint64_t seed, std::uint64_t first_batch);
  ~SequenceLoader();
  SequenceLoader(const SequenceLoader&) = delete;
  SequenceLoader& operator=(const SequenceLoader&) = delete;

  /// The next batch (waits for the background thread when it is behind).
  SequenceBatch next();

 private:
  SequenceBatch assemble(std::uint64_t index) const;
  void produce();

  const FrameCache& cache_;
  std::vector<std::size_t> clips_;
  std::vector<double> cumulative_weight_;   // clips drawn in proportion to their usable starts
  std::vector<std::vector<float>> labels_;  // per clip and frame: 1 unsafe, 0 safe, -1 unknown
  models::Normalisation normalisation_;
  int batch_, length_, ahead_;
  std::uint64_t seed_, next_index_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<SequenceBatch> ready_;
  bool stopping_ = false;
  std::exception_ptr failure_;
  std::thread worker_;
};

}  // namespace lsre::train
