// The VLM half of `lsre label --config vlm.toml`: the key frames of every clip
// judged through an OpenAI-compatible endpoint, clips in parallel up to the
// config's max_in_flight, each clip's labels.csv written once all its key
// frames are done. Ctrl-C stops the requests in flight; answers already
// received are in the cache, so the same command resumes where it stopped.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "lsre/dataset/clip.hpp"
#include "lsre/dataset/labels_csv.hpp"

namespace lsre::tools {

struct VlmLabellingOptions {
  std::string dataset;      ///< --dataset (the default cache lives there)
  std::string config_path;  ///< --config
  std::string dbc_path;     ///< decodes each clip's can.log for s_t and Δs
  int every = 10;
  bool write_teacher_json = true;  ///< false for all but shard 0 of a sharded run (the same file from each)
};

/// Reads a clip's labels.csv, checked against its meta.json.
using ReadClipLabels = std::function<std::vector<dataset::FrameLabel>(const dataset::ClipMeta&)>;
/// Called once per labelled clip, from one thread at a time.
using ClipLabelled = std::function<void(const dataset::ClipMeta&, const std::vector<dataset::FrameLabel>&)>;

/// Labels `clips`; prints a progress line and a summary. Returns 0 when every
/// key frame was labelled, 1 when some could not be (their frames are left
/// empty; a rerun asks for them again), 130 or 143 when the run was stopped by
/// SIGINT or SIGTERM. Throws std::runtime_error on a broken config, clip or
/// endpoint, after printing the summary of what was done.
int run_vlm_labelling(const std::vector<std::string>& clips, const VlmLabellingOptions& run,
                      const ReadClipLabels& read_labels, const ClipLabelled& labelled);

}  // namespace lsre::tools
