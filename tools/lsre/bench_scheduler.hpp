// `lsre bench scheduler`: runs the daemon's deadline loop (PeriodicTask under
// a Watchdog, with the process set up as lsred will set it up) with a
// synthetic compute load, and reports how well this machine keeps the period:
// start jitter, compute time, overruns and deadline misses. It answers "can
// this host hold a 100 ms tick?" before any model is involved.
#pragma once

#include <CLI/CLI.hpp>

namespace lsre::tools {

/// Adds the `scheduler` subcommand to `bench`; its exit status goes to `exit_code`.
void add_bench_scheduler_command(CLI::App& bench, int& exit_code);

}  // namespace lsre::tools
