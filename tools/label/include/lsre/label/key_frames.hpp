// Sparse supervision (paper section IV.B): the teacher judges one frame in
// `every`, and its judgement holds for the frames after it up to the next key
// frame. A key frame whose judgement failed leaves its frames unlabelled:
// nothing is guessed.
#pragma once

#include <optional>
#include <vector>

#include "lsre/dataset/labels_csv.hpp"

namespace lsre::label {

/// 0, every, 2 * every, ... below `frames`.
[[nodiscard]] std::vector<int> key_frames(int frames, int every);

struct KeyFrameVerdict {
  bool unsafe = false;
  float confidence = 0.0F;
};

/// Writes the teacher columns of `labels`: verdicts[i] (empty: failed) belongs
/// to key frame i * every and holds up to the next key frame.
void apply_key_frame_verdicts(std::vector<dataset::FrameLabel>& labels,
                              const std::vector<std::optional<KeyFrameVerdict>>& verdicts, int every);

}  // namespace lsre::label
