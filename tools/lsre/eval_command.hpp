// `lsre eval`: runs Monitor (the daemon's code) over a dataset's test clips
// with the model and its ablations beside the baselines, and writes the
// paper's Tables I-IV, the ablations and Fig. 3-style plots (eval_command.cpp).
#pragma once

#include <CLI/CLI.hpp>

namespace lsre::tools {

/// Adds the `eval` subcommand to `app`; its exit status goes to `exit_code`.
void add_eval_command(CLI::App& app, int& exit_code);

}  // namespace lsre::tools
