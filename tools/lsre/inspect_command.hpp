// `lsre inspect MODEL`: what a model file holds, checked as lsred would
// check it: its metadata (architecture, normalisation, K, gamma, delta,
// thresholds, views, data hash, source revision), every tensor with dtype
// and shape, the parameter count and the file's SHA-256 for lsred.toml.
#pragma once

#include <CLI/CLI.hpp>

namespace lsre::tools {

/// Adds the `inspect` subcommand to `app`; its exit status goes to `exit_code`.
void add_inspect_command(CLI::App& app, int& exit_code);

}  // namespace lsre::tools
