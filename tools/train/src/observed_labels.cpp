// observed_labels (see observed_labels.hpp).
#include "lsre/train/observed_labels.hpp"

#include <algorithm>

namespace lsre::train {

std::vector<std::optional<bool>> observed_labels(const std::vector<dataset::FrameLabel>& labels) {
  std::vector<std::optional<bool>> observed(labels.size());
  const bool any_key_frame =
      std::any_of(labels.begin(), labels.end(), [](const dataset::FrameLabel& label) { return label.key_frame; });
  if (!any_key_frame) {
    for (std::size_t t = 0; t < labels.size(); ++t) observed[t] = labels[t].teacher_unsafe;
    return observed;
  }
  // The previous key frame, when it holds a judgement (a failed VLM answer
  // leaves its key frame empty, and nothing is carried across it). A plain
  // index with a "none" value: GCC 12 at -Os reads an optional<size_t> here
  // as maybe uninitialized.
  const std::size_t none = labels.size();
  std::size_t previous = none;
  for (std::size_t t = 0; t < labels.size(); ++t) {
    if (!labels[t].key_frame) continue;
    if (!labels[t].teacher_unsafe) {
      previous = none;
      continue;
    }
    observed[t] = labels[t].teacher_unsafe;
    if (previous != none && *labels[previous].teacher_unsafe == *labels[t].teacher_unsafe) {
      for (std::size_t between = previous + 1; between < t; ++between) observed[between] = labels[t].teacher_unsafe;
    }
    previous = t;
  }
  return observed;
}

namespace {

/// `labels` with each judgement under `min_confidence` removed; the truth and
/// the key frames stay.
std::vector<dataset::FrameLabel> confident_judgements(std::vector<dataset::FrameLabel> labels, float min_confidence) {
  for (dataset::FrameLabel& label : labels) {
    // A judgement without a confidence (a teacher that gives none) is kept:
    // nothing says it is unsure.
    if (label.teacher_conf && *label.teacher_conf < min_confidence) {
      label.teacher_unsafe.reset();
      label.teacher_conf.reset();
    }
  }
  return labels;
}

}  // namespace

std::vector<std::optional<bool>> training_labels(const std::vector<dataset::FrameLabel>& labels,
                                                 const LabelReading& reading) {
  const std::vector<dataset::FrameLabel> confident = confident_judgements(labels, reading.min_confidence);
  if (reading.holding == LabelHolding::observed) return observed_labels(confident);
  std::vector<std::optional<bool>> held(confident.size());
  for (std::size_t t = 0; t < confident.size(); ++t) held[t] = confident[t].teacher_unsafe;
  return held;
}

}  // namespace lsre::train
