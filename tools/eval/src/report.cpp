// Building the evaluation report (see report.hpp).
#include "lsre/eval/report.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "lsre/eval/metrics.hpp"
#include "lsre/models/hysteresis.hpp"
#include "paper_figures.hpp"

namespace lsre::eval {
namespace {

using nlohmann::json;

const std::vector<std::string> kCategories = {"emergency_vehicle", "construction_zone", "school_bus"};
const std::vector<std::string> kVariants = {"indist", "fewshot"};
const std::vector<std::string> kMethods = {"Always-Safe", "Heuristic", "VLM-Only", "LSRE"};

/// A method's flags on one clip.
using FlagsOf = std::function<std::vector<bool>(const ClipResult&)>;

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
FlagsOf method_flags(const std::string& method, bool for_events = false) {
  if (method == "Always-Safe") return [](const ClipResult& clip) { return std::vector<bool>(clip.truth.size()); };
  if (method == "Heuristic") return [](const ClipResult& clip) { return clip.heuristic; };
  if (method == "VLM-Only") return [](const ClipResult& clip) { return clip.teacher_every_frame; };
  if (for_events) return [](const ClipResult& clip) { return state_or_warning(clip.shipped); };
  return [](const ClipResult& clip) { return clip.shipped.flagged; };
}

bool is_scenario(const ClipResult& clip) { return clip.meta.category != "normal"; }

json counts_json(const FrameCounts& counts) {
  return {{"frames", counts.frames()},
          {"accuracy", counts.accuracy()},
          {"recall", counts.recall()},
          {"false_alarm_rate", counts.false_alarm_rate()},
          {"f1", counts.f1()}};
}

json events_json(const EventSummary& events) {
  return {{"events", events.events}, {"recall", events.recall()}, {"mean_lead_s", events.mean_lead_s()}};
}

/// Frame counts of `flags` over the clips that `keep` selects.
FrameCounts frames_of(const std::vector<ClipResult>& clips, const FlagsOf& flags,
                      const std::function<bool(const ClipResult&)>& keep) {
  FrameCounts counts;
  for (const ClipResult& clip : clips) {
    if (keep(clip)) counts += count_frames(clip.truth, flags(clip));
  }
  return counts;
}

EventSummary events_of(const std::vector<ClipResult>& clips, const FlagsOf& flags,
                       const std::function<bool(const ClipResult&)>& keep, double window_s) {
  EventSummary summary;
  for (const ClipResult& clip : clips) {
    if (keep(clip)) summary.add(score_events(clip.meta.events, flags(clip), clip.meta.fps, window_s));
  }
  return summary;
}

json frame_detection(const std::vector<ClipResult>& clips) {
  json rows = json::array();
  for (const std::string& variant : kVariants) {
    for (const std::string& category : kCategories) {
      for (const std::string& method : kMethods) {
        json row = counts_json(frames_of(clips, method_flags(method), [&](const ClipResult& clip) {
          return clip.meta.category == category && clip.meta.variant == variant;
        }));
        row.update({{"category", category}, {"variant", variant}, {"method", method}});
        rows.push_back(row);
      }
    }
    for (const std::string& method : kMethods) {
      json row = counts_json(frames_of(clips, method_flags(method), [&](const ClipResult& clip) {
        return is_scenario(clip) && clip.meta.variant == variant;
      }));
      row.update({{"category", "overall"}, {"variant", variant}, {"method", method}});
      rows.push_back(row);
    }
  }
  return rows;
}

json event_warning(const std::vector<ClipResult>& clips, double window_s) {
  json rows = json::array();
  for (const std::string& method : kMethods) {
    if (method == "Always-Safe") continue;  // it detects nothing
    json row = {{"method", method}};
    for (const std::string& category : kCategories) {
      row[category] = events_json(events_of(
          clips, method_flags(method, true), [&](const ClipResult& clip) { return clip.meta.category == category; },
          window_s));
    }
    row["overall"] = events_json(events_of(clips, method_flags(method, true), is_scenario, window_s));
    rows.push_back(row);
  }
  return rows;
}

/// Where a method's false alarms fall over the normal drives (metrics.hpp).
json spread_along_drives(const std::vector<ClipResult>& clips, const FlagsOf& flags,
                         const std::function<bool(const ClipResult&)>& keep) {
  std::vector<std::vector<bool>> drives;
  for (const ClipResult& clip : clips) {
    if (keep(clip)) drives.push_back(flags(clip));
  }
  const FalseAlarmSpread spread = false_alarm_spread(drives);
  return {{"drives", spread.drives},
          {"drives_alarmed", spread.drives_alarmed},
          {"worst_drive_rate", spread.worst_drive_rate},
          {"by_tenth_of_drive", spread.by_tenth}};
}

json false_alarms(const std::vector<ClipResult>& clips, const models::ModelMetadata& model) {
  const auto normal = [](const ClipResult& clip) { return clip.meta.category == "normal"; };
  const FlagsOf state_unfiltered = [&](const ClipResult& clip) {
    return below_centre(clip.shipped.state_signal, clip.shipped.faults, model.state_band);
  };
  const FlagsOf warning = [](const ClipResult& clip) { return clip.shipped.warning; };
  const FlagsOf warning_unfiltered = [&](const ClipResult& clip) {
    return below_centre(clip.shipped.value, clip.shipped.faults, model.warning_band);
  };
  double minutes = 0.0;
  for (const ClipResult& clip : clips) minutes += normal(clip) ? clip.meta.frames / clip.meta.fps / 60.0 : 0.0;
  json rows = json::array();
  const auto row = [&](const std::string& method, const FlagsOf& flags) {
    const FrameCounts counts = frames_of(clips, flags, normal);
    json item = {{"method", method}, {"frames", counts.frames()}, {"false_alarm_rate", counts.false_alarm_rate()}};
    item.update(spread_along_drives(clips, flags, normal));
    rows.push_back(item);
  };
  row("LSRE w/o filter", state_unfiltered);
  row("LSRE", method_flags("LSRE"));
  row("LSRE warning w/o filter", warning_unfiltered);
  row("LSRE warning", warning);
  row("Heuristic", method_flags("Heuristic"));
  row("VLM-Only", method_flags("VLM-Only"));
  return {{"minutes", minutes}, {"rows", rows}};
}

double percentile_ms(std::vector<std::int64_t> values, double share) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(share * static_cast<double>(values.size() - 1) + 0.5);
  return static_cast<double>(values[index]) / 1e6;
}

json latency(const std::vector<ClipResult>& clips, const ReportContext& context) {
  std::vector<std::int64_t> steps;
  for (const ClipResult& clip : clips)
    steps.insert(steps.end(), clip.shipped.step_ns.begin(), clip.shipped.step_ns.end());
  return {{"engine", context.engine},
          {"steps", steps.size()},
          {"median_ms", percentile_ms(steps, 0.5)},
          {"p95_ms", percentile_ms(steps, 0.95)},
          {"p99_ms", percentile_ms(steps, 0.99)},
          {"vlm_only", "not measured: the teacher here is the emulated one (no endpoint was called)"}};
}

/// One ablation: a signal per clip, flagged through `band` or below its centre.
json ablation_row(const std::vector<ClipResult>& clips, const std::string& name,
                  const std::function<const std::vector<float>&(const ClipResult&)>& signal, bool hysteresis,
                  models::HysteresisBand band, double window_s) {
  const FlagsOf flags = [&](const ClipResult& clip) {
    return hysteresis ? hysteresis_flags(signal(clip), clip.shipped.faults, band)
                      : below_centre(signal(clip), clip.shipped.faults, band);
  };
  const FrameCounts scenario = frames_of(clips, flags, is_scenario);
  const FrameCounts normal = frames_of(clips, flags, [](const ClipResult& clip) { return !is_scenario(clip); });
  const EventSummary events = events_of(clips, flags, is_scenario, window_s);
  return {{"name", name},
          {"hysteresis", hysteresis},
          {"accuracy", scenario.accuracy()},
          {"recall", scenario.recall()},
          {"normal_false_alarm_rate", normal.false_alarm_rate()},
          {"event_recall", events.recall()},
          {"mean_lead_s", events.mean_lead_s()}};
}

/// Each signal alone, through its own band or without: the state's
/// (averaged g_t), g_t itself through the state's band, and V_t (and its K
/// and gamma variants) through the warning's band.
json ablations(const std::vector<ClipResult>& clips, const models::ModelMetadata& model,
               const std::vector<RolloutVariant>& variants, double window_s) {
  json rows = json::array();
  const auto state = [](const ClipResult& clip) -> const std::vector<float>& { return clip.shipped.state_signal; };
  const auto margin = [](const ClipResult& clip) -> const std::vector<float>& { return clip.shipped.margin; };
  const auto value = [](const ClipResult& clip) -> const std::vector<float>& { return clip.shipped.value; };
  char shipped[96];
  std::snprintf(shipped, sizeof(shipped), "V_t, K = %d, gamma = %.2f (warning)", model.horizon,
                static_cast<double>(model.gamma));
  const std::string state_name = "g_t over " + std::to_string(model.state_window) + " ticks (state)";
  for (const bool filtered : {true, false}) {
    rows.push_back(ablation_row(clips, state_name, state, filtered, model.state_band, window_s));
    if (model.state_window > 1) {
      rows.push_back(ablation_row(clips, "g_t (K = 0)", margin, filtered, model.state_band, window_s));
    }
    rows.push_back(ablation_row(clips, shipped, value, filtered, model.warning_band, window_s));
  }
  for (std::size_t v = 0; v < variants.size(); ++v) {
    const auto variant = [v](const ClipResult& clip) -> const std::vector<float>& { return clip.variant_values[v]; };
    rows.push_back(ablation_row(clips, "V_t, " + variants[v].name, variant, true, model.warning_band, window_s));
  }
  return rows;
}

json counterfactuals(const std::vector<ClipResult>& clips, const std::vector<models::ActionPlan>& plans) {
  json rows = json::array();
  for (std::size_t plan = 0; plan < plans.size(); ++plan) {
    double unsafe_sum = 0.0, safe_sum = 0.0;
    long unsafe_frames = 0, safe_frames = 0, unsafe_raised = 0;
    for (const ClipResult& clip : clips) {
      for (std::size_t t = 0; t < clip.truth.size(); ++t) {
        if (clip.shipped.faults[t] != 0) continue;  // no values on a FAULT frame
        const double change = clip.shipped.counterfactual_values[t][plan] - clip.shipped.value[t];
        if (clip.truth[t]) {
          unsafe_sum += change;
          ++unsafe_frames;
          unsafe_raised += change > 0.0 ? 1 : 0;
        } else {
          safe_sum += change;
          ++safe_frames;
        }
      }
    }
    rows.push_back(
        {{"plan", plans[plan].name},
         {"mean_change_unsafe", unsafe_frames > 0 ? unsafe_sum / static_cast<double>(unsafe_frames) : 0.0},
         {"mean_change_safe", safe_frames > 0 ? safe_sum / static_cast<double>(safe_frames) : 0.0},
         {"raised_on_unsafe", unsafe_frames > 0 ? static_cast<double>(unsafe_raised) / unsafe_frames : 0.0}});
  }
  return rows;
}

json header(const std::vector<ClipResult>& clips, const models::ModelMetadata& model, const ReportContext& context) {
  long frames = 0, fault_frames = 0;
  for (const ClipResult& clip : clips) {
    frames += static_cast<long>(clip.truth.size());
    for (const std::uint32_t faults : clip.shipped.faults) fault_frames += faults != 0 ? 1 : 0;
  }
  return {{"dataset", context.dataset},
          {"dataset_seeds", context.dataset_seeds},
          {"split", context.split},
          {"clips", clips.size()},
          {"frames", frames},
          {"fault_frames", fault_frames},
          {"model", context.model_path},
          {"model_sha256", context.model_sha256},
          {"model_source_revision", model.source_revision},
          {"model_data_hash", model.data_hash},
          {"state", "g_t averaged over " + std::to_string(model.state_window) + " ticks"},
          {"state_band", {model.state_band.theta_low, model.state_band.theta_high}},
          {"warning", "V_t"},
          {"warning_band", {model.warning_band.theta_low, model.warning_band.theta_high}},
          {"rig_horizontal_fov_deg", model.horizontal_fov_deg},
          {"horizon", model.horizon},
          {"gamma", model.gamma},
          {"teacher", context.teacher},
          {"heuristic",
           "unsafe while the ego moves and an active hazard is within its rule's range (30 m emergency vehicle, "
           "60 m closure, 40 m school bus); blind to compliance"},
          {"lead_window_s", context.lead_window_s},
          {"engine", context.engine},
          {"threads", context.threads},
          {"seconds", context.seconds}};
}

}  // namespace

json build_report(const std::vector<ClipResult>& clips, const models::ModelMetadata& model,
                  const std::vector<models::ActionPlan>& plans, const std::vector<RolloutVariant>& variants,
                  const ReportContext& context) {
  return {{"header", header(clips, model, context)},
          {"frame_detection", frame_detection(clips)},
          {"event_warning", event_warning(clips, context.lead_window_s)},
          {"false_alarms", false_alarms(clips, model)},
          {"latency", latency(clips, context)},
          {"ablations", ablations(clips, model, variants, context.lead_window_s)},
          {"counterfactuals", counterfactuals(clips, plans)},
          {"paper", paper_figures()}};
}

}  // namespace lsre::eval
