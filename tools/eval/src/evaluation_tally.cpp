// Tallying clips for the report (see evaluation_tally.hpp).
#include "lsre/eval/evaluation_tally.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "lsre/models/hysteresis.hpp"

namespace lsre::eval {
namespace {

using nlohmann::json;

// A FAULT frame is flagged whatever its signal says, as Monitor reports it
// (never SAFE on broken input): its margin and value mean nothing.
std::vector<bool> hysteresis_flags(const std::vector<float>& signal, const std::vector<std::uint32_t>& faults,
                                   models::HysteresisBand band) {
  models::Hysteresis hysteresis(band.theta_low, band.theta_high);
  std::vector<bool> flags;
  for (std::size_t t = 0; t < signal.size(); ++t) flags.push_back(hysteresis.update(signal[t]) || faults[t] != 0);
  return flags;
}

/// Without the filter: flagged below the band's centre.
std::vector<bool> below_centre(const std::vector<float>& signal, const std::vector<std::uint32_t>& faults,
                               models::HysteresisBand band) {
  const float centre = 0.5F * (band.theta_low + band.theta_high);
  std::vector<bool> flags;
  for (std::size_t t = 0; t < signal.size(); ++t) flags.push_back(!(signal[t] >= centre) || faults[t] != 0);
  return flags;
}

/// A method's flags: for LSRE in Table I (frames) the risk state, in Table II
/// (events and lead) the state or the early warning.
std::vector<bool> method_flags(const ClipResult& clip, const std::string& method, bool for_events) {
  if (method == "Always-Safe") return std::vector<bool>(clip.truth.size());
  if (method == "Heuristic") return clip.heuristic;
  if (method == "VLM-Only") return clip.teacher_every_frame;
  return for_events ? state_or_warning(clip.shipped) : clip.shipped.flagged;
}

/// The ablation rows: each signal alone, through its own band or without:
/// the state's (averaged g_t), g_t itself through the state's band, and V_t
/// (and its K and gamma variants) through the warning's band.
struct AblationSignal {
  std::string name;
  bool hysteresis;
  std::function<const std::vector<float>&(const ClipResult&)> signal;
  models::HysteresisBand band;
};

std::vector<AblationSignal> ablation_signals(const TallySettings& settings) {
  const models::ModelMetadata& model = settings.model;
  const auto state = [](const ClipResult& clip) -> const std::vector<float>& { return clip.shipped.state_signal; };
  const auto margin = [](const ClipResult& clip) -> const std::vector<float>& { return clip.shipped.margin; };
  const auto value = [](const ClipResult& clip) -> const std::vector<float>& { return clip.shipped.value; };
  char shipped[96];
  std::snprintf(shipped, sizeof(shipped), "V_t, K = %d, gamma = %.2f (warning)", model.horizon,
                static_cast<double>(model.gamma));
  const std::string state_name = "g_t over " + std::to_string(model.state_window) + " ticks (state)";
  std::vector<AblationSignal> signals;
  for (const bool filtered : {true, false}) {
    signals.push_back({state_name, filtered, state, model.state_band});
    if (model.state_window > 1) signals.push_back({"g_t (K = 0)", filtered, margin, model.state_band});
    signals.push_back({shipped, filtered, value, model.warning_band});
  }
  for (std::size_t v = 0; v < settings.variants.size(); ++v) {
    const auto variant = [v](const ClipResult& clip) -> const std::vector<float>& { return clip.variant_values[v]; };
    signals.push_back({"V_t, " + settings.variants[v].name, true, variant, model.warning_band});
  }
  return signals;
}

void add_scenario_clip(EvaluationTally& tally, const ClipResult& clip, double window_s) {
  for (const std::string& method : kReportMethods) {
    const FrameCounts counts = count_frames(clip.truth, method_flags(clip, method, false));
    tally.frame_detection[clip.meta.category + "/" + clip.meta.variant + "/" + method] += counts;
    tally.frame_detection["overall/" + clip.meta.variant + "/" + method] += counts;
    if (method == "Always-Safe") continue;  // it detects nothing
    EventSummary events;
    events.add(score_events(clip.meta.events, method_flags(clip, method, true), clip.meta.fps, window_s));
    tally.events[method + "/" + clip.meta.category] += events;
    tally.events[method + "/overall"] += events;
  }
}

void add_normal_drive(EvaluationTally& tally, const ClipResult& clip, const models::ModelMetadata& model) {
  const MonitorTrace& shipped = clip.shipped;
  const std::vector<std::pair<std::string, std::vector<bool>>> rows = {
      {"LSRE w/o filter", below_centre(shipped.state_signal, shipped.faults, model.state_band)},
      {"LSRE", shipped.flagged},
      {"LSRE warning w/o filter", below_centre(shipped.value, shipped.faults, model.warning_band)},
      {"LSRE warning", shipped.warning},
      {"Heuristic", clip.heuristic},
      {"VLM-Only", clip.teacher_every_frame}};
  for (const auto& [method, flags] : rows) {
    FalseAlarmTally& row = tally.false_alarms[method];
    row.frames += count_frames(clip.truth, flags);
    row.spread.add_drive(flags);
  }
  tally.normal_drive_us += std::llround(clip.meta.frames / clip.meta.fps * 1e6);
}

void add_counterfactuals(EvaluationTally& tally, const ClipResult& clip) {
  for (std::size_t plan = 0; plan < tally.counterfactuals.size(); ++plan) {
    ValueChangeCounts& row = tally.counterfactuals[plan].by_category[clip.meta.category];
    for (std::size_t t = 0; t < clip.truth.size(); ++t) {
      if (clip.shipped.faults[t] != 0) continue;  // no values on a FAULT frame
      const double change = clip.shipped.counterfactual_values[t][plan] - clip.shipped.value[t];
      const std::int64_t nano = std::llround(change * 1e9);
      if (clip.truth[t]) {
        row.unsafe_change_nano += nano;
        ++row.unsafe_frames;
        row.unsafe_raised += change > 0.0 ? 1 : 0;
      } else {
        row.safe_change_nano += nano;
        ++row.safe_frames;
      }
    }
  }
}

/// The held action's tick-to-tick change of V_t over consecutive safe frames
/// with neither a FAULT.
void add_value_noise(EvaluationTally& tally, const ClipResult& clip) {
  ValueNoiseCounts& row = tally.value_noise[clip.meta.category];
  for (std::size_t t = 1; t < clip.truth.size(); ++t) {
    if (clip.truth[t] || clip.truth[t - 1] || clip.shipped.faults[t] != 0 || clip.shipped.faults[t - 1] != 0) continue;
    row.tick_change_nano += std::llround(std::abs(clip.shipped.value[t] - clip.shipped.value[t - 1]) * 1e9);
    ++row.ticks;
  }
}

/// Each branch frame's V of each plan against the simulator's branch. V is
/// read as the warning reads it without its filter: unsafe below the band's centre.
void add_branch_checks(EvaluationTally& tally, const ClipResult& clip, const models::HysteresisBand& band) {
  const float centre = 0.5F * (band.theta_low + band.theta_high);
  const PlanBranches& branches = clip.branches;
  for (std::size_t b = 0; b < branches.frames.size(); ++b) {
    const auto frame = static_cast<std::size_t>(branches.frames[b]);
    if (clip.shipped.faults.at(frame) != 0) continue;
    for (std::size_t plan = 0; plan < tally.branch_checks.size(); ++plan) {
      const float value = plan == 0 ? clip.shipped.value[frame] : clip.shipped.counterfactual_values[frame][plan - 1];
      const bool warned = !(value >= centre);
      const bool broken = branches.broken.at(b).at(plan);
      BranchAgreementCounts& row = tally.branch_checks[plan].by_category[clip.meta.category];
      ++row.pairs;
      row.agreed += warned == broken ? 1 : 0;
      row.broken += broken ? 1 : 0;
      row.warned += warned ? 1 : 0;
    }
  }
}

// ---- JSON ----

long count_field(const json& object, const char* field, const std::string& where) {
  const auto value = object.find(field);
  if (value == object.end() || !value->is_number_integer() || value->get<long long>() < 0) {
    throw std::runtime_error(where + ": " + field + ": missing or not a count");
  }
  return static_cast<long>(value->get<long long>());
}

std::int64_t integer_field(const json& object, const char* field, const std::string& where) {
  const auto value = object.find(field);
  if (value == object.end() || !value->is_number_integer()) {
    throw std::runtime_error(where + ": " + field + ": missing or not a whole number");
  }
  return value->get<std::int64_t>();
}

const json& member(const json& object, const char* field, const std::string& where) {
  const auto value = object.find(field);
  if (!object.is_object() || value == object.end()) throw std::runtime_error(where + ": " + field + ": missing");
  return *value;
}

json frames_to_json(const FrameCounts& counts) {
  return {counts.true_positives, counts.false_positives, counts.true_negatives, counts.false_negatives};
}

FrameCounts frames_from_json(const json& json_counts, const std::string& where) {
  if (!json_counts.is_array() || json_counts.size() != 4 ||
      !std::all_of(json_counts.begin(), json_counts.end(),
                   [](const json& x) { return x.is_number_integer() && x.get<long long>() >= 0; })) {
    throw std::runtime_error(where + ": expected four counts [tp, fp, tn, fn]");
  }
  return {json_counts[0].get<long>(), json_counts[1].get<long>(), json_counts[2].get<long>(),
          json_counts[3].get<long>()};
}

json events_to_json(const EventSummary& events) {
  return {{"events", events.events}, {"detected", events.detected}, {"lead_sum_us", events.lead_sum_us}};
}

EventSummary events_from_json(const json& object, const std::string& where) {
  EventSummary events;
  events.events = count_field(object, "events", where);
  events.detected = count_field(object, "detected", where);
  events.lead_sum_us = integer_field(object, "lead_sum_us", where);
  if (events.detected > events.events) throw std::runtime_error(where + ": more events detected than there are");
  return events;
}

json spread_to_json(const DriveSpreadCounts& spread) {
  return {{"drives", spread.drives},
          {"drives_alarmed", spread.drives_alarmed},
          {"worst_drive_rate", spread.worst_drive_rate},
          {"flagged_by_tenth", spread.flagged_by_tenth},
          {"frames_by_tenth", spread.frames_by_tenth}};
}

DriveSpreadCounts spread_from_json(const json& object, const std::string& where) {
  DriveSpreadCounts spread;
  spread.drives = count_field(object, "drives", where);
  spread.drives_alarmed = count_field(object, "drives_alarmed", where);
  const json& worst = member(object, "worst_drive_rate", where);
  if (!worst.is_number() || !(worst.get<double>() >= 0.0 && worst.get<double>() <= 1.0)) {
    throw std::runtime_error(where + ": worst_drive_rate: not a share from 0 to 1");
  }
  spread.worst_drive_rate = worst.get<double>();
  for (const auto& [field, parts] : {std::pair{"flagged_by_tenth", &spread.flagged_by_tenth},
                                     std::pair{"frames_by_tenth", &spread.frames_by_tenth}}) {
    const json& values = member(object, field, where);
    if (!values.is_array() || values.size() != parts->size()) {
      throw std::runtime_error(where + ": " + field + ": expected " + std::to_string(parts->size()) + " counts");
    }
    for (std::size_t part = 0; part < parts->size(); ++part) {
      if (!values[part].is_number_integer() || values[part].get<long long>() < 0) {
        throw std::runtime_error(where + ": " + field + ": not a count");
      }
      (*parts)[part] = values[part].get<long>();
    }
  }
  return spread;
}

template <typename Value>
std::map<std::string, Value> map_from_json(const json& object, const std::string& where,
                                           Value (*from)(const json&, const std::string&)) {
  if (!object.is_object()) throw std::runtime_error(where + ": not an object");
  std::map<std::string, Value> values;
  for (const auto& [key, item] : object.items()) values[key] = from(item, where + "." + key);
  return values;
}

std::string plan_name(const json& row, const std::string& where) {
  const json& plan = member(row, "plan", where);
  if (!plan.is_string()) throw std::runtime_error(where + ": plan: not a name");
  return plan.get<std::string>();
}

/// A plan row's counts by category, each an object.
const json& categories(const json& row, const std::string& where) {
  const json& by_category = member(row, "by_category", where);
  if (!by_category.is_object()) throw std::runtime_error(where + ": by_category: not an object");
  for (const auto& [category, counts] : by_category.items()) {
    if (!counts.is_object()) throw std::runtime_error(where + ": by_category." + category + ": not an object");
  }
  return by_category;
}

/// Adds `theirs` to `mine` row by row, each row's counts by category; both
/// must name the same plans in the same order.
template <typename PlanRow>
void add_plan_rows(std::vector<PlanRow>& mine, const std::vector<PlanRow>& theirs, const std::string& what) {
  for (std::size_t i = 0; i < mine.size(); ++i) {
    if (mine[i].plan != theirs[i].plan) {
      throw std::invalid_argument(what + " plan " + std::to_string(i) + " is \"" + mine[i].plan +
                                  "\" in one tally and \"" + theirs[i].plan + "\" in the other");
    }
    for (const auto& [category, counts] : theirs[i].by_category) mine[i].by_category[category] += counts;
  }
}

}  // namespace

ValueChangeCounts& ValueChangeCounts::operator+=(const ValueChangeCounts& other) noexcept {
  unsafe_change_nano += other.unsafe_change_nano;
  safe_change_nano += other.safe_change_nano;
  unsafe_frames += other.unsafe_frames;
  safe_frames += other.safe_frames;
  unsafe_raised += other.unsafe_raised;
  return *this;
}

ValueNoiseCounts& ValueNoiseCounts::operator+=(const ValueNoiseCounts& other) noexcept {
  tick_change_nano += other.tick_change_nano;
  ticks += other.ticks;
  return *this;
}

BranchAgreementCounts& BranchAgreementCounts::operator+=(const BranchAgreementCounts& other) noexcept {
  pairs += other.pairs;
  agreed += other.agreed;
  broken += other.broken;
  warned += other.warned;
  return *this;
}

EvaluationTally& EvaluationTally::operator+=(const EvaluationTally& other) {
  if (ablations.size() != other.ablations.size() || counterfactuals.size() != other.counterfactuals.size() ||
      branch_checks.size() != other.branch_checks.size()) {
    throw std::invalid_argument("tallies of different ablations or counterfactual plans cannot be added");
  }
  for (std::size_t i = 0; i < ablations.size(); ++i) {
    if (ablations[i].name != other.ablations[i].name || ablations[i].hysteresis != other.ablations[i].hysteresis) {
      throw std::invalid_argument("ablation " + std::to_string(i) + " is \"" + ablations[i].name +
                                  "\" in one tally and \"" + other.ablations[i].name + "\" in the other");
    }
    ablations[i].scenario += other.ablations[i].scenario;
    ablations[i].normal += other.ablations[i].normal;
    ablations[i].events += other.ablations[i].events;
  }
  add_plan_rows(counterfactuals, other.counterfactuals, "counterfactual");
  add_plan_rows(branch_checks, other.branch_checks, "branch-check");
  clips += other.clips;
  frames += other.frames;
  fault_frames += other.fault_frames;
  lowest_seed = std::min(lowest_seed, other.lowest_seed);
  highest_seed = std::max(highest_seed, other.highest_seed);
  normal_drive_us += other.normal_drive_us;
  for (const auto& [key, counts] : other.frame_detection) frame_detection[key] += counts;
  for (const auto& [key, summary] : other.events) events[key] += summary;
  for (const auto& [key, row] : other.false_alarms) {
    false_alarms[key].frames += row.frames;
    false_alarms[key].spread += row.spread;
  }
  for (const auto& [category, counts] : other.value_noise) value_noise[category] += counts;
  for (const auto& [micros, steps] : other.step_us) step_us[micros] += steps;
  return *this;
}

EvaluationTally empty_tally(const TallySettings& settings) {
  EvaluationTally tally;
  for (const AblationSignal& signal : ablation_signals(settings)) {
    tally.ablations.push_back({signal.name, signal.hysteresis, {}, {}, {}});
  }
  tally.branch_checks.push_back({kHeldActionPlan, {}});
  for (const models::ActionPlan& plan : settings.plans) {
    tally.counterfactuals.push_back({plan.name, {}});
    tally.branch_checks.push_back({plan.name, {}});
  }
  return tally;
}

void add_clip(EvaluationTally& tally, const ClipResult& clip, const TallySettings& settings) {
  const bool normal = clip.meta.category == "normal";
  ++tally.clips;
  tally.frames += static_cast<long>(clip.truth.size());
  for (const std::uint32_t faults : clip.shipped.faults) tally.fault_frames += faults != 0 ? 1 : 0;
  tally.lowest_seed = std::min(tally.lowest_seed, clip.meta.seed);
  tally.highest_seed = std::max(tally.highest_seed, clip.meta.seed);
  if (normal) {
    add_normal_drive(tally, clip, settings.model);
  } else {
    add_scenario_clip(tally, clip, settings.lead_window_s);
  }
  const std::vector<AblationSignal> signals = ablation_signals(settings);
  for (std::size_t i = 0; i < signals.size(); ++i) {
    const AblationSignal& signal = signals[i];
    const std::vector<bool> flags = signal.hysteresis
                                        ? hysteresis_flags(signal.signal(clip), clip.shipped.faults, signal.band)
                                        : below_centre(signal.signal(clip), clip.shipped.faults, signal.band);
    AblationTally& row = tally.ablations.at(i);
    (normal ? row.normal : row.scenario) += count_frames(clip.truth, flags);
    if (!normal) row.events.add(score_events(clip.meta.events, flags, clip.meta.fps, settings.lead_window_s));
  }
  add_counterfactuals(tally, clip);
  add_value_noise(tally, clip);
  add_branch_checks(tally, clip, settings.model.warning_band);
  for (const std::int64_t step_ns : clip.shipped.step_ns) ++tally.step_us[step_ns / 1000];
}

double step_percentile_ms(const std::map<std::int64_t, long>& step_us, double share) {
  long steps = 0;
  for (const auto& [micros, count] : step_us) steps += count;
  if (steps == 0) return 0.0;
  const auto index = static_cast<long>(share * static_cast<double>(steps - 1) + 0.5);
  long seen = 0;
  for (const auto& [micros, count] : step_us) {
    seen += count;
    if (seen > index) return static_cast<double>(micros) / 1e3;
  }
  return static_cast<double>(step_us.rbegin()->first) / 1e3;
}

json tally_to_json(const EvaluationTally& tally) {
  json frame_detection = json::object(), events = json::object(), false_alarms = json::object();
  for (const auto& [key, counts] : tally.frame_detection) frame_detection[key] = frames_to_json(counts);
  for (const auto& [key, summary] : tally.events) events[key] = events_to_json(summary);
  for (const auto& [key, row] : tally.false_alarms) {
    false_alarms[key] = {{"frames", frames_to_json(row.frames)}, {"spread", spread_to_json(row.spread)}};
  }
  json ablations = json::array(), counterfactuals = json::array(), steps = json::array();
  for (const AblationTally& row : tally.ablations) {
    ablations.push_back({{"name", row.name},
                         {"hysteresis", row.hysteresis},
                         {"scenario", frames_to_json(row.scenario)},
                         {"normal", frames_to_json(row.normal)},
                         {"events", events_to_json(row.events)}});
  }
  for (const CounterfactualTally& row : tally.counterfactuals) {
    json by_category = json::object();
    for (const auto& [category, counts] : row.by_category) {
      by_category[category] = {{"unsafe_change_nano", counts.unsafe_change_nano},
                               {"safe_change_nano", counts.safe_change_nano},
                               {"unsafe_frames", counts.unsafe_frames},
                               {"safe_frames", counts.safe_frames},
                               {"unsafe_raised", counts.unsafe_raised}};
    }
    counterfactuals.push_back({{"plan", row.plan}, {"by_category", by_category}});
  }
  json value_noise = json::object();
  for (const auto& [category, counts] : tally.value_noise) {
    value_noise[category] = {{"tick_change_nano", counts.tick_change_nano}, {"ticks", counts.ticks}};
  }
  json branch_checks = json::array();
  for (const BranchCheckTally& row : tally.branch_checks) {
    json by_category = json::object();
    for (const auto& [category, counts] : row.by_category) {
      by_category[category] = {
          {"pairs", counts.pairs}, {"agreed", counts.agreed}, {"broken", counts.broken}, {"warned", counts.warned}};
    }
    branch_checks.push_back({{"plan", row.plan}, {"by_category", by_category}});
  }
  for (const auto& [micros, count] : tally.step_us) steps.push_back({micros, count});
  return {{"clips", tally.clips},
          {"frames", tally.frames},
          {"fault_frames", tally.fault_frames},
          {"lowest_seed", tally.lowest_seed},
          {"highest_seed", tally.highest_seed},
          {"normal_drive_us", tally.normal_drive_us},
          {"frame_detection", frame_detection},
          {"events", events},
          {"false_alarms", false_alarms},
          {"ablations", ablations},
          {"counterfactuals", counterfactuals},
          {"value_noise", value_noise},
          {"branch_checks", branch_checks},
          {"step_us", steps}};
}

EvaluationTally tally_from_json(const json& object, const std::string& where) {
  if (!object.is_object()) throw std::runtime_error(where + ": not an object");
  EvaluationTally tally;
  tally.clips = count_field(object, "clips", where);
  tally.frames = count_field(object, "frames", where);
  tally.fault_frames = count_field(object, "fault_frames", where);
  for (const auto& [field, seed] :
       {std::pair{"lowest_seed", &tally.lowest_seed}, std::pair{"highest_seed", &tally.highest_seed}}) {
    const json& value = member(object, field, where);
    if (!value.is_number_unsigned()) throw std::runtime_error(where + ": " + field + ": not a seed");
    *seed = value.get<std::uint64_t>();
  }
  tally.normal_drive_us = count_field(object, "normal_drive_us", where);
  tally.frame_detection = map_from_json<FrameCounts>(member(object, "frame_detection", where),
                                                     where + ": frame_detection", frames_from_json);
  tally.events = map_from_json<EventSummary>(member(object, "events", where), where + ": events", events_from_json);
  const json& false_alarms = member(object, "false_alarms", where);
  if (!false_alarms.is_object()) throw std::runtime_error(where + ": false_alarms: not an object");
  for (const auto& [key, row] : false_alarms.items()) {
    const std::string place = where + ": false_alarms." + key;
    tally.false_alarms[key] = {frames_from_json(member(row, "frames", place), place + ".frames"),
                               spread_from_json(member(row, "spread", place), place + ".spread")};
  }
  for (const json& row : member(object, "ablations", where)) {
    const std::string place = where + ": ablations";
    const json& name = member(row, "name", place);
    const json& hysteresis = member(row, "hysteresis", place);
    if (!name.is_string() || !hysteresis.is_boolean()) throw std::runtime_error(place + ": name or hysteresis");
    tally.ablations.push_back({name.get<std::string>(), hysteresis.get<bool>(),
                               frames_from_json(member(row, "scenario", place), place + ".scenario"),
                               frames_from_json(member(row, "normal", place), place + ".normal"),
                               events_from_json(member(row, "events", place), place + ".events")});
  }
  for (const json& row : member(object, "counterfactuals", where)) {
    const std::string place = where + ": counterfactuals";
    CounterfactualTally& plan = tally.counterfactuals.emplace_back();
    plan.plan = plan_name(row, place);
    for (const auto& [category, counts] : categories(row, place).items()) {
      const std::string at = place + "." + plan.plan + "." + category;
      plan.by_category[category] = {integer_field(counts, "unsafe_change_nano", at),
                                    integer_field(counts, "safe_change_nano", at),
                                    count_field(counts, "unsafe_frames", at), count_field(counts, "safe_frames", at),
                                    count_field(counts, "unsafe_raised", at)};
    }
  }
  const json& value_noise = member(object, "value_noise", where);
  if (!value_noise.is_object()) throw std::runtime_error(where + ": value_noise: not an object");
  for (const auto& [category, counts] : value_noise.items()) {
    const std::string at = where + ": value_noise." + category;
    tally.value_noise[category] = {integer_field(counts, "tick_change_nano", at), count_field(counts, "ticks", at)};
  }
  for (const json& row : member(object, "branch_checks", where)) {
    const std::string place = where + ": branch_checks";
    BranchCheckTally& plan = tally.branch_checks.emplace_back();
    plan.plan = plan_name(row, place);
    for (const auto& [category, counts] : categories(row, place).items()) {
      const std::string at = place + "." + plan.plan + "." + category;
      plan.by_category[category] = {count_field(counts, "pairs", at), count_field(counts, "agreed", at),
                                    count_field(counts, "broken", at), count_field(counts, "warned", at)};
    }
  }
  for (const json& entry : member(object, "step_us", where)) {
    if (!entry.is_array() || entry.size() != 2 || !entry[0].is_number_integer() || !entry[1].is_number_integer() ||
        entry[1].get<long long>() < 0) {
      throw std::runtime_error(where + ": step_us: expected [microseconds, steps] pairs");
    }
    tally.step_us[entry[0].get<std::int64_t>()] += entry[1].get<long>();
  }
  return tally;
}

}  // namespace lsre::eval
