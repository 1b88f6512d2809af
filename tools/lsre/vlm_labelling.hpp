// The VLM half of `lsre label --config vlm.toml` as a command: the config,
// Ctrl-C, the progress line, the summary and the exit status around
// label::label_clips_with_vlm. Ctrl-C stops the requests in flight; answers
// already received are in the cache, so the same command resumes.
#pragma once

#include <string>
#include <vector>

#include "lsre/label/vlm_labelling.hpp"

namespace lsre::tools {

struct VlmLabellingOptions {
  std::string dataset;      ///< --dataset (the default cache lives there)
  std::string config_path;  ///< --config
  std::string dbc_path;     ///< decodes each clip's can.log for s_t and Δs
  int every = 10;
  bool write_teacher_json = true;  ///< false for all but shard 0 of a sharded run (the same file from each)
};

using label::ClipLabelled;
using label::ReadClipLabels;

/// Labels `clips`; prints a progress line and a summary. Returns 0 when every
/// key frame was labelled, 1 when some could not be (their frames are left
/// empty; a rerun asks for them again), 130 or 143 when the run was stopped by
/// SIGINT or SIGTERM. Throws std::runtime_error on a broken config, clip or
/// endpoint, after printing the summary of what was done.
int run_vlm_labelling(const std::vector<std::string>& clips, const VlmLabellingOptions& run,
                      const ReadClipLabels& read_labels, const ClipLabelled& labelled);

}  // namespace lsre::tools
