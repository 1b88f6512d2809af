// The `lsre` command: parses the command line and hands over to a subcommand.
// Each subcommand lives in its own file and registers itself here.
#include <CLI/CLI.hpp>

#include "bench_model.hpp"
#include "bench_scheduler.hpp"
#include "blas_tuning.hpp"
#include "eval_command.hpp"
#include "inspect_command.hpp"
#include "label_command.hpp"
#include "monitor.hpp"
#include "sim_command.hpp"
#ifdef LSRE_WITH_TRAINING
#include "train_command.hpp"
#endif

int main(int argc, char** argv) {
  lsre::tools::tune_openblas(argv);
  CLI::App app{"lsre: semantic-risk monitor tools (simulation, labelling, training, evaluation, benchmarks)"};
  app.require_subcommand(1);
  int exit_code = 0;

  CLI::App* bench = app.add_subcommand("bench", "Measure lsre's real-time and model performance");
  bench->require_subcommand(1);
  lsre::tools::add_bench_model_command(*bench, exit_code);
  lsre::tools::add_bench_scheduler_command(*bench, exit_code);
  lsre::tools::add_eval_command(app, exit_code);
  lsre::tools::add_inspect_command(app, exit_code);
  lsre::tools::add_label_command(app, exit_code);
  lsre::tools::add_monitor_command(app, exit_code);
  lsre::tools::add_sim_command(app, exit_code);
#ifdef LSRE_WITH_TRAINING
  lsre::tools::add_train_command(app, exit_code);
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    // CLI11 prints the message; its own exit codes (105 for a failed check,
    // 106 for a missing option, ...) become the project's one usage status, 2,
    // as the subcommands' own refusals exit. --help stays 0.
    return app.exit(error) == 0 ? 0 : 2;
  }
  return exit_code;
}
