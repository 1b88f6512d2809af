// lsred's recordings as training data: the clips in a recorder spool, and
// which of them `lsre train --recordings` can learn from. A recording is
// taken when the teacher has labelled it (lsre label --config) and it has a
// valid ego state at every frame; a recording of a CAN fault (frames without
// an ego state) is for diagnosis, not for training, and is skipped by name.
#pragma once

#include <string>
#include <vector>

namespace lsre::dataset {

/// The recordings in `spool` (folders with a meta.json, not partial), in
/// name order. Throws std::runtime_error naming the spool when it is not a
/// folder or holds none.
[[nodiscard]] std::vector<std::string> recordings_in(const std::string& spool);

struct RecordingSelection {
  std::vector<std::string> taken;  ///< recording folders to train on
  struct Skipped {
    std::string folder;
    std::string reason;
  };
  std::vector<Skipped> skipped;
  long taken_frames = 0;
  long labelled_frames = 0;  ///< of the taken recordings, frames with a teacher label
};

/// Which recordings in `spool` training can use, each skipped one with its reason.
[[nodiscard]] RecordingSelection select_training_recordings(const std::string& spool, const std::string& dbc_path);

}  // namespace lsre::dataset
