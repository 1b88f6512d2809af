// Training labels as a VLM gives them (docs/architecture.md section 4). The teacher
// judges key frames only (one in ten); labels.csv holds its judgement held
// over the nine frames after each. Holding invents labels right after every
// change (about 0.45 s of lag at each onset), so training reads them this way
// instead: a key frame's judgement is an observation; a frame between two key
// frames that agree carries their label; a frame between key frames that
// disagree, or after the last key frame, is unknown. Reading them held (as
// labels.csv has them, the paper's assumption of a label stable over each
// ten-frame window) stays as the ablation. Either reading may also leave out
// the judgements the teacher was unsure of (LabelReading::min_confidence).
#pragma once

#include <optional>
#include <vector>

#include "lsre/dataset/labels_csv.hpp"

namespace lsre::train {

/// One entry per frame: the label training may use, or nothing. Clips whose
/// labels.csv marks no key frame (a teacher that judged every frame) are taken
/// as they are.
std::vector<std::optional<bool>> observed_labels(const std::vector<dataset::FrameLabel>& labels);

enum class LabelHolding {
  observed,  ///< observed_labels: key frames, and frames between agreeing key frames
  held,      ///< labels.csv as written: each key frame's judgement held over the frames after it (the ablation)
};

/// How both training stages read labels.csv.
struct LabelReading {
  LabelHolding holding = LabelHolding::observed;
  /// A judgement the teacher gave with a confidence below this is read as no
  /// answer (as a failed VLM answer is: nothing is carried across it); 0 reads
  /// every judgement, as the presets do: leaving the unsure ones out sharpens
  /// the risk state and costs the warning its lead (tools/train/README.md).
  float min_confidence = 0.0F;
};

/// The labels training uses, read as `reading` says.
std::vector<std::optional<bool>> training_labels(const std::vector<dataset::FrameLabel>& labels,
                                                 const LabelReading& reading);

}  // namespace lsre::train
