// `lsre sim`: simulated clips in the format of docs/architecture.md section 6, one
// scenario at a time or the whole evaluation dataset (`lsre sim dataset`),
// with a progress line and an optional preview image.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace lsre::tools {

/// Adds the `sim` subcommand to `app`; its exit status goes to `exit_code`.
void add_sim_command(CLI::App& app, int& exit_code);

/// `lsre sim dataset --preset <preset> --out <out>` with its defaults (seed 1,
/// 64 x 64 views), for `lsre eval --preset`. Throws on failure.
void write_dataset_preset(const std::string& preset, const std::string& out);

}  // namespace lsre::tools
