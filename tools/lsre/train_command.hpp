// `lsre train`: the world model and the margin classifier from a labelled
// dataset, into one .safetensors model file, with a progress line
// (losses, frames per second, ETA), per-epoch validation lines and a summary.
#pragma once

#include <CLI/CLI.hpp>

namespace lsre::tools {

/// Adds the `train` subcommand to `app`; its exit status goes to `exit_code`.
void add_train_command(CLI::App& app, int& exit_code);

}  // namespace lsre::tools
