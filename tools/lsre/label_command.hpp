// `lsre label`: the teacher's judgement on one frame in N of every clip of a
// dataset, propagated over the frames up to the next key frame, into each
// clip's labels.csv (paper section IV.B). `--teacher sim` is the emulated
// teacher for simulated clips; `--config vlm.toml` asks a VLM (vlm_labelling.hpp).
#pragma once

#include <CLI/CLI.hpp>

namespace lsre::tools {

/// Adds the `label` subcommand to `app`; its exit status goes to `exit_code`.
void add_label_command(CLI::App& app, int& exit_code);

}  // namespace lsre::tools
