// A shard's tally.json and the merge of shards (see evaluation_shard.hpp).
#include "lsre/eval/evaluation_shard.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace lsre::eval {
namespace {

using nlohmann::json;

const json& field(const json& object, const char* name, const std::string& where) {
  const auto value = object.find(name);
  if (value == object.end()) throw std::runtime_error(where + ": " + name + ": missing");
  return *value;
}

std::string text_field(const json& object, const char* name, const std::string& where) {
  const json& value = field(object, name, where);
  if (!value.is_string()) throw std::runtime_error(where + ": " + name + ": not a string");
  return value.get<std::string>();
}

double number_field(const json& object, const char* name, const std::string& where) {
  const json& value = field(object, name, where);
  if (!value.is_number() || !(value.get<double>() >= 0.0)) {
    throw std::runtime_error(where + ": " + name + ": not a number from 0 up");
  }
  return value.get<double>();
}

/// What every shard of one evaluation must share, named for the error.
std::vector<std::pair<const char*, std::string>> identity(const EvaluationShard& shard) {
  return {{"dataset", shard.dataset},
          {"split", shard.split},
          {"model_sha256", shard.model_sha256},
          {"teacher", shard.teacher},
          {"lead_window_s", std::to_string(shard.lead_window_s)}};
}

}  // namespace

json shard_to_json(const EvaluationShard& shard) {
  json plots = json::array();
  for (const PlotCandidate& plot : shard.plots) {
    plots.push_back(
        {{"key", plot.key}, {"position", plot.position}, {"trace_csv", plot.trace_csv}, {"entry", plot.entry}});
  }
  return {{"shard", shard.shard.name()},
          {"dataset", shard.dataset},
          {"preset", shard.preset},
          {"split", shard.split},
          {"model", shard.model_path},
          {"model_sha256", shard.model_sha256},
          {"teacher", shard.teacher},
          {"lead_window_s", shard.lead_window_s},
          {"threads", shard.threads},
          {"seconds", shard.seconds},
          {"tally", tally_to_json(shard.tally)},
          {"plots", plots}};
}

EvaluationShard shard_from_json(const json& object, const std::string& where) {
  if (!object.is_object()) throw std::runtime_error(where + ": not an object");
  EvaluationShard shard;
  try {
    shard.shard = dataset::parse_shard(text_field(object, "shard", where));
  } catch (const std::invalid_argument& error) {
    throw std::runtime_error(where + ": shard: " + error.what());
  }
  shard.dataset = text_field(object, "dataset", where);
  shard.preset = text_field(object, "preset", where);
  shard.split = text_field(object, "split", where);
  shard.model_path = text_field(object, "model", where);
  shard.model_sha256 = text_field(object, "model_sha256", where);
  shard.teacher = text_field(object, "teacher", where);
  shard.lead_window_s = number_field(object, "lead_window_s", where);
  shard.threads = static_cast<int>(number_field(object, "threads", where));
  shard.seconds = number_field(object, "seconds", where);
  shard.tally = tally_from_json(field(object, "tally", where), where + ": tally");
  const json& plots = field(object, "plots", where);
  if (!plots.is_array()) throw std::runtime_error(where + ": plots: not a list");
  for (const json& plot : plots) {
    const std::string place = where + ": plots";
    const json& position = field(plot, "position", place);
    if (!position.is_number_integer() || position.get<long long>() < 0) {
      throw std::runtime_error(place + ": position: not a place in the split");
    }
    const std::string csv = text_field(plot, "trace_csv", place);
    if (csv.empty() || csv.front() == '/' || csv.find("..") != std::string::npos) {
      throw std::runtime_error(place + ": trace_csv: \"" + csv + "\" is not a path inside the shard's folder");
    }
    shard.plots.push_back({text_field(plot, "key", place), position.get<long>(), csv, field(plot, "entry", place)});
  }
  return shard;
}

EvaluationShard merge_shards(const std::vector<EvaluationShard>& shards) {
  if (shards.empty()) throw std::invalid_argument("no shards to merge");
  const EvaluationShard& first = shards.front();
  const int count = first.shard.count;
  std::vector<bool> seen(static_cast<std::size_t>(count));
  EvaluationShard merged = first;
  merged.shard = {0, 1};
  merged.plots.clear();
  merged.tally = EvaluationTally{};
  merged.tally.ablations = first.tally.ablations;  // the rows' names; their counts are added below
  for (AblationTally& row : merged.tally.ablations) row = {row.name, row.hysteresis, {}, {}, {}};
  for (const CounterfactualTally& row : first.tally.counterfactuals)
    merged.tally.counterfactuals.push_back({row.plan, {}});
  for (const BranchCheckTally& row : first.tally.branch_checks) merged.tally.branch_checks.push_back({row.plan, {}});
  std::map<std::string, PlotCandidate> plots;
  for (const EvaluationShard& shard : shards) {
    const std::string name = "shard " + shard.shard.name();
    if (shard.shard.count != count) {
      throw std::invalid_argument(name + " is one of " + std::to_string(shard.shard.count) + ", shard " +
                                  first.shard.name() + " one of " + std::to_string(count));
    }
    if (seen[static_cast<std::size_t>(shard.shard.index)]) {
      throw std::invalid_argument(name + " is given twice: give each shard's folder once");
    }
    seen[static_cast<std::size_t>(shard.shard.index)] = true;
    const auto mine = identity(shard), theirs = identity(first);
    for (std::size_t i = 0; i < mine.size(); ++i) {
      if (mine[i].second != theirs[i].second) {
        throw std::invalid_argument(name + " ran with " + mine[i].first + " " + mine[i].second + ", shard " +
                                    first.shard.name() + " with " + theirs[i].second);
      }
    }
    merged.tally += shard.tally;
    merged.seconds = std::max(merged.seconds, shard.seconds);
    for (const PlotCandidate& plot : shard.plots) {
      const auto known = plots.find(plot.key);
      if (known == plots.end() || plot.position < known->second.position) plots[plot.key] = plot;
    }
  }
  const auto missing = std::find(seen.begin(), seen.end(), false);
  if (missing != seen.end()) {
    const std::string name = std::to_string(missing - seen.begin()) + "/" + std::to_string(count);
    throw std::invalid_argument("shard " + name +
                                " is missing: give its folder too, or run it first (lsre eval --shard " + name + ")");
  }
  for (auto& [key, plot] : plots) merged.plots.push_back(plot);
  return merged;
}

}  // namespace lsre::eval
