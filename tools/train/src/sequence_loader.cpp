// SequenceLoader (see sequence_loader.hpp).
#include "lsre/train/sequence_loader.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>

#include "lsre/train/observed_labels.hpp"

namespace lsre::train {
namespace {

constexpr std::size_t kBatchesAhead = 3;

}  // namespace

models::Normalisation normalisation_of(const FrameCache& cache, const std::vector<std::size_t>& clips) {
  std::array<double, 6> sum{}, square{};
  double count = 0.0;
  for (const std::size_t index : clips) {
    for (const dataset::EgoSample& sample : cache.clips()[index].ego) {
      for (std::size_t k = 0; k < 6; ++k) {
        const double value = k < 4 ? sample.ego[k] : sample.action[k - 4];
        sum[k] += value;
        square[k] += value * value;
      }
      count += 1.0;
    }
  }
  models::Normalisation n;
  for (std::size_t k = 0; k < 6; ++k) {
    const double mean = sum[k] / count;
    const double deviation = std::sqrt(std::max(0.0, square[k] / count - mean * mean));
    // A quantity that never changes in the data (a steering command always 0) is left unscaled.
    const auto spread = static_cast<float>(deviation > 1e-3 ? deviation : 1.0);
    (k < 4 ? n.ego_mean : n.action_mean).push_back(static_cast<float>(mean));
    (k < 4 ? n.ego_std : n.action_std).push_back(spread);
  }
  return n;
}

void normalised_ego_and_action(const CachedClip& clip, int first, int count, const models::Normalisation& n,
                               float* ego_out, float* action_out) {
  const std::size_t ego_dim = n.ego_mean.size();
  const std::size_t action_dim = n.action_mean.size();
  for (int i = 0; i < count; ++i) {
    const dataset::EgoSample& sample = clip.ego[static_cast<std::size_t>(first + i)];
    for (std::size_t k = 0; k < ego_dim; ++k) {
      ego_out[static_cast<std::size_t>(i) * ego_dim + k] = (sample.ego[k] - n.ego_mean[k]) / n.ego_std[k];
    }
    for (std::size_t k = 0; k < action_dim; ++k) {
      action_out[static_cast<std::size_t>(i) * action_dim + k] =
          (sample.action[k] - n.action_mean[k]) / n.action_std[k];
    }
  }
}

SequenceLoader::SequenceLoader(const FrameCache& cache, std::vector<std::size_t> clips,
                               const std::vector<std::size_t>& unlabelled_clips,
                               const models::Normalisation& normalisation, LabelReading labels, int batch, int length,
                               int ahead, std::uint64_t seed, std::uint64_t first_batch)
    : cache_(cache),
      clips_(std::move(clips)),
      normalisation_(normalisation),
      batch_(batch),
      length_(length),
      ahead_(ahead),
      seed_(seed),
      next_index_(first_batch) {
  const std::size_t labelled_clips = clips_.size();
  clips_.insert(clips_.end(), unlabelled_clips.begin(), unlabelled_clips.end());
  double total = 0.0;
  for (std::size_t i = 0; i < clips_.size(); ++i) {
    const std::size_t clip = clips_[i];
    std::vector<float>& clip_labels = labels_.emplace_back();
    if (i < labelled_clips) {
      for (const std::optional<bool>& label : training_labels(cache_.clips()[clip].labels, labels)) {
        clip_labels.push_back(label ? (*label ? 1.0F : 0.0F) : -1.0F);
      }
    } else {
      clip_labels.assign(cache_.clips()[clip].labels.size(), -1.0F);
    }
    const int frames = cache_.clips()[clip].meta.frames;
    if (frames < length_) {
      throw std::runtime_error(cache_.clips()[clip].name + ": " + std::to_string(frames) +
                               " frames, shorter than the training sequence length " + std::to_string(length_));
    }
    total += frames - length_ + 1;
    cumulative_weight_.push_back(total);
  }
  if (clips_.empty()) throw std::runtime_error("no training clips");
  worker_ = std::thread([this] { produce(); });
}

SequenceLoader::~SequenceLoader() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  worker_.join();
}

SequenceBatch SequenceLoader::next() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [this] { return !ready_.empty() || failure_ != nullptr; });
  if (failure_ != nullptr && ready_.empty()) std::rethrow_exception(failure_);
  SequenceBatch batch = std::move(ready_.front());
  ready_.pop_front();
  lock.unlock();
  changed_.notify_all();
  return batch;
}

void SequenceLoader::produce() {
  try {
    for (;;) {
      std::uint64_t index = 0;
      {
        std::unique_lock lock(mutex_);
        changed_.wait(lock, [this] { return stopping_ || ready_.size() < kBatchesAhead; });
        if (stopping_) return;
        index = next_index_++;
      }
      SequenceBatch batch = assemble(index);
      {
        const std::lock_guard lock(mutex_);
        ready_.push_back(std::move(batch));
      }
      changed_.notify_all();
    }
  } catch (...) {
    const std::lock_guard lock(mutex_);
    failure_ = std::current_exception();
    changed_.notify_all();
  }
}

SequenceBatch SequenceLoader::assemble(std::uint64_t index) const {
  std::mt19937_64 random(seed_ * 0x9E3779B97F4A7C15ULL + index);
  std::uniform_real_distribution<double> pick(0.0, cumulative_weight_.back());
  const auto frame_bytes = static_cast<std::int64_t>(cache_.frame_bytes());
  const auto ego_dim = static_cast<std::int64_t>(normalisation_.ego_mean.size());
  const auto action_dim = static_cast<std::int64_t>(normalisation_.action_mean.size());
  const int frames = length_ + ahead_;
  SequenceBatch batch;
  batch.views = torch::empty({length_, batch_, frame_bytes}, torch::kUInt8);
  batch.ego = torch::empty({length_, batch_, ego_dim});
  batch.action = torch::empty({frames, batch_, action_dim});
  batch.unsafe = torch::zeros({frames, batch_});
  batch.known = torch::zeros({frames, batch_});
  std::vector<float> ego(static_cast<std::size_t>(frames * ego_dim)),
      action(static_cast<std::size_t>(frames * action_dim));
  for (int b = 0; b < batch_; ++b) {
    const double draw = pick(random);
    const auto slot = static_cast<std::size_t>(
        std::upper_bound(cumulative_weight_.begin(), cumulative_weight_.end(), draw) - cumulative_weight_.begin());
    const std::size_t picked = std::min(slot, clips_.size() - 1);
    const CachedClip& clip = cache_.clips()[clips_[picked]];
    std::uniform_int_distribution<int> start_of(0, clip.meta.frames - length_);
    const int start = start_of(random);
    const int in_clip = std::min(frames, clip.meta.frames - start);
    normalised_ego_and_action(clip, start, in_clip, normalisation_, ego.data(), action.data());
    for (int t = 0; t < frames; ++t) {
      const int source = std::min(t, in_clip - 1);  // past the clip's end: its last action, no label
      std::memcpy(batch.action[t][b].data_ptr<float>(), action.data() + source * action_dim,
                  sizeof(float) * action_dim);
      const float label = t < in_clip ? labels_[picked][static_cast<std::size_t>(start + t)] : -1.0F;
      const auto at = static_cast<std::size_t>(t) * static_cast<std::size_t>(batch_) + static_cast<std::size_t>(b);
      batch.unsafe.data_ptr<float>()[at] = label > 0.0F ? 1.0F : 0.0F;
      batch.known.data_ptr<float>()[at] = label >= 0.0F ? 1.0F : 0.0F;
      if (t >= length_) continue;
      std::memcpy(batch.views[t][b].data_ptr<std::uint8_t>(),
                  cache_.frame(clip.first_frame + static_cast<std::size_t>(start + t)), cache_.frame_bytes());
      std::memcpy(batch.ego[t][b].data_ptr<float>(), ego.data() + t * ego_dim, sizeof(float) * ego_dim);
    }
  }
  return batch;
}

}  // namespace lsre::train
