// label_clips_with_vlm: the VLM half of `lsre label --config vlm.toml`. The
// key frames of every clip are judged through an OpenAI-compatible endpoint,
// clips in parallel up to the config's max_in_flight, and each clip's
// labels.csv is written once all its key frames are done. A stop request
// ends the requests in flight; answers already received are in the cache, so
// the same run resumes where it stopped. The command around it prints the
// progress, the summary and the exit status.
#pragma once

#include <atomic>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "lsre/dataset/clip.hpp"
#include "lsre/dataset/labels_csv.hpp"
#include "lsre/label/vlm_teacher.hpp"

namespace lsre::label {

struct VlmLabellingSettings {
  std::string dbc_path;  ///< decodes each clip's can.log for s_t and Δs
  int every = 10;        ///< a key frame every this many frames
};

/// Reads a clip's labels.csv, checked against its meta.json.
using ReadClipLabels = std::function<std::vector<dataset::FrameLabel>(const dataset::ClipMeta&)>;
/// Called once per labelled clip, from one thread at a time.
using ClipLabelled = std::function<void(const dataset::ClipMeta&, const std::vector<dataset::FrameLabel>&)>;

struct VlmLabellingOutcome {
  VlmRunStats stats;
  std::vector<KeyFrameFailure> failures;  ///< key frames left unlabelled (a rerun asks again)
  long clips_done = 0;                    ///< clips whose labels.csv was written
  long key_frames_done = 0;
  std::exception_ptr error;  ///< the first broken clip or endpoint (the run stopped there); null when none
};

/// Labels `clips`. `stop` stops the run when set (by a signal handler); this
/// function sets it too on the first error, so that the other requests in
/// flight end at once. on_progress(key frames done, clips done) comes about
/// every 200 ms on this thread.
[[nodiscard]] VlmLabellingOutcome label_clips_with_vlm(const std::vector<std::string>& clips, const VlmTeacher& teacher,
                                                       const std::string& api_key, const VlmLabellingSettings& settings,
                                                       const ReadClipLabels& read_labels, const ClipLabelled& labelled,
                                                       std::atomic<bool>& stop,
                                                       const std::function<void(long, long)>& on_progress);

/// How many key frames `clips` have, a key frame every `every` frames.
[[nodiscard]] long count_key_frames(const std::vector<std::string>& clips, int every);

/// The dataset's teacher.json for a VLM teacher: the endpoint, model, prompt
/// (with its SHA-256) and request settings, so that a report can say who
/// labelled it. Throws naming the file when it cannot be written.
void write_vlm_teacher_json(const std::string& dataset, const VlmConfig& config, int every);

}  // namespace lsre::label
