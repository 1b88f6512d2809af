// The pixel probe (`lsre train --probe`): can the camera rig's pixels tell
// the hazards at all? A small supervised CNN, the model's own conv stack
// shared by the views, sees frames t and t - 2 of every view (stacked as six
// channels, so that flashing lights and motion show) and the ego state, and
// learns the teacher's observed labels of the training clips directly. Its
// accuracy on the val clips against the ground truth, per category, bounds
// what a world model can learn from the same pixels: a rig where the probe
// cannot tell a hazard at its rule's distance is not worth training on.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "lsre/models/architecture.hpp"

namespace lsre::train {

struct ProbeOptions {
  std::string dataset;  ///< labelled dataset with splits.json
  std::string dbc_path;
  models::ModelArchitecture architecture;  ///< views, image size and conv stack
  int epochs = 6;
  int batch = 64;
  int frame_gap = 2;  ///< the second frame is t - frame_gap; 0: frame t twice, the probe sees no motion
  /// The split it is scored on: "val", or "test" of a development dataset (a
  /// dataset made with another seed, whose test split nothing is chosen on).
  std::string scored_split = "val";
  double learning_rate = 1e-3;
  int threads = 2;
  std::uint64_t seed = 1;
};

struct ProbeObserver {
  std::function<void(std::size_t done, std::size_t total)> on_cache;
  /// (epoch, epochs, frames done in the epoch, frames per epoch, mean loss so far)
  std::function<void(int, int, std::int64_t, std::int64_t, double)> on_progress;
};

/// Trains the probe and returns its report: per category of the scored split
/// (and "all") the frames, accuracy, recall and false-alarm rate against the
/// ground truth, with Always-Safe beside them, and the rig it saw (from the
/// clips' meta.json). Throws std::invalid_argument for a scored split other
/// than val or test, or a frame gap below 0.
nlohmann::json run_probe(const ProbeOptions& options, const ProbeObserver& observer);

}  // namespace lsre::train
