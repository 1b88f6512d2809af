// `lsre monitor`: watches a running lsred from another process over DDS. A
// terminal view with the state, V_t as a moving sparkline, latency and
// deadline misses, refreshed with every report; `--once` prints one report
// as JSON and exits (for scripts and health checks). `--can IFACE` watches
// the CAN risk frame instead, through the E2E checks (can_monitor.hpp).
#pragma once

#include <CLI/CLI.hpp>

namespace lsre::tools {

/// Adds the `monitor` subcommand to `app`; its exit status goes to `exit_code`.
void add_monitor_command(CLI::App& app, int& exit_code);

}  // namespace lsre::tools
