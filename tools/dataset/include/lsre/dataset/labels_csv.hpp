// labels.csv of a clip (docs/architecture.md section 6):
// frame,t_s,gt_unsafe,teacher_unsafe,teacher_conf,key_frame, an empty field
// where a value is unknown. Read strictly (a wrong header, a bad value or a
// missing frame names the file and line) and written atomically.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace lsre::dataset {

struct FrameLabel {
  int frame = 0;
  double t_s = 0.0;
  std::optional<bool> gt_unsafe;       ///< ground truth (simulated clips, annotated drives)
  std::optional<bool> teacher_unsafe;  ///< the teacher's judgement, held from the last key frame
  std::optional<float> teacher_conf;   ///< its confidence, 0..1
  bool key_frame = false;              ///< the teacher judged this very frame
};

/// Frames in order 0, 1, 2, ...; throws std::runtime_error "<path>:<line>: ...".
std::vector<FrameLabel> read_labels_csv(const std::string& path);

/// Writes `path` through a temporary file and a rename; throws on I/O errors.
void write_labels_csv(const std::string& path, const std::vector<FrameLabel>& labels);

}  // namespace lsre::dataset
