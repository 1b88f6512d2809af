// Shard: one of COUNT parts of a job over clips (a Kubernetes Indexed Job's
// pod, a Slurm array task), for `lsre sim dataset`, `lsre label` and
// `lsre eval --shard INDEX/COUNT`. A clip belongs to the shard its path
// relative to the dataset hashes to: the same split whatever order the clips
// are listed in or which other clips exist, balanced over many clips, and a
// shard rerun alone after a failure redoes exactly its own clips.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

namespace lsre::dataset {

struct Shard {
  int index = 0;
  int count = 1;

  /// Whether the clip at `relative_path` (relative to the dataset, e.g. "school_bus_indist_0003") is this shard's.
  [[nodiscard]] bool owns(std::string_view relative_path) const noexcept;
  [[nodiscard]] bool is_whole() const noexcept { return count == 1; }
  /// "2/4"; "1/1" for the whole job.
  [[nodiscard]] std::string name() const;
};

/// "INDEX/COUNT", 0 <= INDEX < COUNT <= 100000. Throws std::invalid_argument
/// saying what is accepted.
[[nodiscard]] Shard parse_shard(std::string_view text);

/// Reads one environment variable; empty when it is unset.
using EnvironmentLookup = std::function<std::string(const char* name)>;
[[nodiscard]] std::string process_environment(const char* name);

/// Shard INDEX of `count`, INDEX taken from the scheduler: JOB_COMPLETION_INDEX
/// (a Kubernetes Indexed Job, 0-based) or SLURM_ARRAY_TASK_ID minus
/// SLURM_ARRAY_TASK_MIN, over SLURM_ARRAY_TASK_STEP (a Slurm job array, which
/// may start at 1 or step by more than one). Throws
/// std::invalid_argument naming the variable when neither is set or a value
/// is not an index below `count`.
[[nodiscard]] Shard shard_from_environment(int count, const EnvironmentLookup& lookup = process_environment);

/// A command's shard from its options: `shard` ("INDEX/COUNT") when given,
/// else `shards` COUNT with the index from the environment, else the whole
/// job (both empty / 0). Throws std::invalid_argument when both are given.
[[nodiscard]] Shard chosen_shard(const std::string& shard, int shards,
                                 const EnvironmentLookup& lookup = process_environment);

}  // namespace lsre::dataset
