// `lsre bench model`: times Monitor::step stage by stage (encode, filter,
// rollout, whole step; median and p99 over many ticks on one thread) for the
// CPU engine, and the same model run by the libtorch modules in the same run,
// with the ratio between them and the GFLOP/s achieved against this core's
// measured GEMM peak.
#pragma once

#include <CLI/CLI.hpp>

namespace lsre::tools {

/// Adds the `model` subcommand to `bench`; its exit status goes to `exit_code`.
void add_bench_model_command(CLI::App& bench, int& exit_code);

}  // namespace lsre::tools
