// Key frames and propagation (see key_frames.hpp).
#include "lsre/label/key_frames.hpp"

#include <stdexcept>

namespace lsre::label {

std::vector<int> key_frames(int frames, int every) {
  if (every < 1) throw std::invalid_argument("--every must be at least 1");
  std::vector<int> keys;
  for (int frame = 0; frame < frames; frame += every) keys.push_back(frame);
  return keys;
}

void apply_key_frame_verdicts(std::vector<dataset::FrameLabel>& labels,
                              const std::vector<std::optional<KeyFrameVerdict>>& verdicts, int every) {
  if (verdicts.size() != key_frames(static_cast<int>(labels.size()), every).size()) {
    throw std::invalid_argument("one verdict per key frame expected");
  }
  for (std::size_t frame = 0; frame < labels.size(); ++frame) {
    const std::optional<KeyFrameVerdict>& verdict = verdicts[frame / static_cast<std::size_t>(every)];
    dataset::FrameLabel& label = labels[frame];
    label.key_frame = frame % static_cast<std::size_t>(every) == 0;
    label.teacher_unsafe = verdict ? std::optional<bool>(verdict->unsafe) : std::nullopt;
    label.teacher_conf = verdict ? std::optional<float>(verdict->confidence) : std::nullopt;
  }
}

}  // namespace lsre::label
