// check_clip: whether a clip folder is whole and readable, as `lsre inspect
// CLIP` reports it: meta.json, one decodable image per frame and view, all
// of a view the same size, a can.log that gives every ego quantity at every
// frame, and, when present, one row per frame in labels.csv and reports.csv
// (a recording's). A recording of a CAN fault may lack the ego state on the
// frames lsred reported FAULT, and only there. Every problem names the file
// and what is wrong.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "lsre/dataset/clip.hpp"

namespace lsre::dataset {

struct ClipCheck {
  ClipMeta meta;
  std::vector<std::string> image_sizes;  ///< "64x64" per view, in meta.json's order
  std::size_t labelled_frames = 0;       ///< rows of labels.csv with a teacher label; 0 without the file
  bool has_labels = false;
  std::size_t report_rows = 0;  ///< rows of reports.csv; 0 without the file
  bool has_reports = false;
  /// A recording's frames without a valid ego state (a CAN fault, reported
  /// FAULT in its reports.csv). Any other clip has a valid ego state at every frame.
  std::vector<int> frames_without_ego;
};

/// Checks `folder`; throws std::runtime_error naming the file and the problem.
ClipCheck check_clip(const std::string& folder, const std::string& dbc_path);

}  // namespace lsre::dataset
