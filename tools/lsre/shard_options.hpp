// The --shard and --shards options that `lsre sim dataset`, `lsre label` and
// `lsre eval` share (dataset::chosen_shard turns them into a Shard).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace lsre::tools {

/// Adds --shard INDEX/COUNT and --shards COUNT to `command`; `what` says what a shard does there.
inline void add_shard_options(CLI::App* command, std::string& shard, int& shards, const std::string& what) {
  command->add_option("--shard", shard, "INDEX/COUNT: " + what);
  command
      ->add_option("--shards", shards,
                   "COUNT shards, the index from JOB_COMPLETION_INDEX (Kubernetes) or SLURM_ARRAY_TASK_ID (Slurm)")
      ->check(CLI::Range(1, 100000));
}

}  // namespace lsre::tools
