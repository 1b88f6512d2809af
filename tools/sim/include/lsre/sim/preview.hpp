// A preview of a clip for a person to look at: the four views of chosen
// frames side by side, one row per frame, enlarged, each row captioned with
// its frame, time and ground-truth label.
#pragma once

#include <string>
#include <vector>

namespace lsre::sim {

/// Reads `clip` (cam/<view>/NNNNNN.png, labels.csv) and writes the preview PNG to `path`.
/// Throws std::runtime_error naming the missing file.
void write_preview(const std::string& clip, const std::vector<int>& frames, const std::string& path);

}  // namespace lsre::sim
