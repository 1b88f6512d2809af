// Shards of a job over clips (see shard.hpp).
#include "lsre/dataset/shard.hpp"

#include <charconv>
#include <cstdlib>
#include <stdexcept>

#include "lsre/dataset/stable_hash.hpp"

namespace lsre::dataset {
namespace {

constexpr int kMostShards = 100000;

// FNV-1a's low bits follow the last characters closely (clip names differ in
// their last digits); a finaliser (splitmix64's) spreads every input bit over them.
std::uint64_t mixed(std::uint64_t x) noexcept {
  x ^= x >> 30;
  x *= 0xBF58476D1CE4E5B9ULL;
  x ^= x >> 27;
  x *= 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// A whole decimal number from `text`, or -1.
long long whole_number(std::string_view text) {
  long long value = -1;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  return error == std::errc() && end == text.data() + text.size() && !text.empty() ? value : -1;
}

}  // namespace

bool Shard::owns(std::string_view relative_path) const noexcept {
  if (count <= 1) return true;
  StableHash hash;
  hash.add(std::string(relative_path));
  return static_cast<int>(mixed(hash.value()) % static_cast<std::uint64_t>(count)) == index;
}

std::string Shard::name() const { return std::to_string(index) + "/" + std::to_string(count); }

Shard parse_shard(std::string_view text) {
  const std::size_t slash = text.find('/');
  const long long index = slash == std::string_view::npos ? -1 : whole_number(text.substr(0, slash));
  const long long count = slash == std::string_view::npos ? -1 : whole_number(text.substr(slash + 1));
  if (index < 0 || count < 1 || count > kMostShards || index >= count) {
    throw std::invalid_argument("--shard " + std::string(text) +
                                ": expected INDEX/COUNT with 0 <= INDEX < COUNT <= 100000, e.g. 0/4");
  }
  return {static_cast<int>(index), static_cast<int>(count)};
}

std::string process_environment(const char* name) {
  const char* value = std::getenv(name);
  return value == nullptr ? std::string() : std::string(value);
}

Shard shard_from_environment(int count, const EnvironmentLookup& lookup) {
  if (count < 1 || count > kMostShards) {
    throw std::invalid_argument("--shards " + std::to_string(count) + ": expected 1 to 100000");
  }
  const auto checked = [count](const std::string& variable, long long index) {
    if (index < 0 || index >= count) {
      throw std::invalid_argument(variable + " is not a shard index below --shards " + std::to_string(count));
    }
    return Shard{static_cast<int>(index), count};
  };
  const std::string kubernetes = lookup("JOB_COMPLETION_INDEX");
  if (!kubernetes.empty()) return checked("JOB_COMPLETION_INDEX=" + kubernetes, whole_number(kubernetes));
  const std::string slurm = lookup("SLURM_ARRAY_TASK_ID");
  if (!slurm.empty()) {
    // An array "1-4" or "0-6:2" numbers its tasks from MIN in steps of STEP.
    const std::string minimum = lookup("SLURM_ARRAY_TASK_MIN"), step_text = lookup("SLURM_ARRAY_TASK_STEP");
    const long long first = minimum.empty() ? 0 : whole_number(minimum);
    const long long step = step_text.empty() ? 1 : whole_number(step_text);
    const long long id = whole_number(slurm);
    const std::string named = "SLURM_ARRAY_TASK_ID=" + slurm +
                              " (SLURM_ARRAY_TASK_MIN=" + (minimum.empty() ? "0" : minimum) +
                              ", SLURM_ARRAY_TASK_STEP=" + (step_text.empty() ? "1" : step_text) + ")";
    if (first < 0 || step < 1 || id < first || (id - first) % step != 0) {
      throw std::invalid_argument(named + " is not a task of an array of whole numbers");
    }
    return checked(named, (id - first) / step);
  }
  throw std::invalid_argument("--shards " + std::to_string(count) +
                              ": neither JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) nor SLURM_ARRAY_TASK_ID (a "
                              "Slurm job array) is set; give --shard INDEX/COUNT");
}

Shard chosen_shard(const std::string& shard, int shards, const EnvironmentLookup& lookup) {
  if (!shard.empty() && shards > 0) {
    throw std::invalid_argument("--shard " + shard + " and --shards " + std::to_string(shards) +
                                ": give one (--shards takes the index from the scheduler)");
  }
  if (!shard.empty()) return parse_shard(shard);
  if (shards > 0) return shard_from_environment(shards, lookup);
  return {};
}

}  // namespace lsre::dataset
