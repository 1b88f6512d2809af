// recordings_in and select_training_recordings (see recordings.hpp).
#include "lsre/dataset/recordings.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "lsre/dataset/clip.hpp"
#include "lsre/dataset/labels_csv.hpp"

namespace lsre::dataset {
namespace {

namespace fs = std::filesystem;

}  // namespace

std::vector<std::string> recordings_in(const std::string& spool) {
  if (!fs::is_directory(spool)) throw std::runtime_error(spool + ": not a folder");
  std::vector<std::string> found;
  for (const fs::directory_entry& entry : fs::directory_iterator(spool)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name.front() == '.' || !fs::exists(entry.path() / "meta.json")) continue;
    found.push_back(entry.path().string());
  }
  std::sort(found.begin(), found.end());
  if (found.empty()) throw std::runtime_error(spool + ": no recording in it (folders with a meta.json)");
  return found;
}

RecordingSelection select_training_recordings(const std::string& spool, const std::string& dbc_path) {
  RecordingSelection selection;
  for (const std::string& folder : recordings_in(spool)) {
    try {
      const ClipMeta meta = load_clip_meta(folder);
      if (meta.source != "lsred") {
        selection.skipped.push_back({folder, "not one of lsred's recordings (source \"" + meta.source + "\")"});
        continue;
      }
      const fs::path labels_path = fs::path(folder) / "labels.csv";
      if (!fs::exists(labels_path)) {
        selection.skipped.push_back({folder, "not labelled yet (lsre label --config vlm.toml " + spool + ")"});
        continue;
      }
      const std::vector<FrameLabel> labels = read_labels_csv(labels_path.string());
      const long labelled = std::count_if(labels.begin(), labels.end(),
                                          [](const FrameLabel& label) { return label.teacher_unsafe.has_value(); });
      if (labelled == 0) {
        selection.skipped.push_back({folder, "labels.csv holds no teacher label"});
        continue;
      }
      (void)read_clip_ego(meta, dbc_path);  // throws at the first frame without an ego state
      selection.taken.push_back(folder);
      selection.taken_frames += meta.frames;
      selection.labelled_frames += labelled;
    } catch (const std::runtime_error& error) {
      selection.skipped.push_back({folder, error.what()});
    }
  }
  return selection;
}

}  // namespace lsre::dataset
