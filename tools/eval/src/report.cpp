// Building the evaluation report (see report.hpp).
#include "lsre/eval/report.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "lsre/eval/evaluation_tally.hpp"
#include "lsre/eval/metrics.hpp"
#include "paper_figures.hpp"

namespace lsre::eval {
namespace {

using nlohmann::json;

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

/// A row the tally may lack (no clip of its kind): all zero.
template <typename Value>
Value row_of(const std::map<std::string, Value>& rows, const std::string& key) {
  const auto row = rows.find(key);
  return row == rows.end() ? Value{} : row->second;
}

json frame_detection(const EvaluationTally& tally) {
  json rows = json::array();
  for (const std::string& variant : kReportVariants) {
    std::vector<std::string> categories = kReportCategories;
    categories.emplace_back("overall");
    for (const std::string& category : categories) {
      for (const std::string& method : kReportMethods) {
        json row = counts_json(row_of(tally.frame_detection, category + "/" + variant + "/" + method));
        row.update({{"category", category}, {"variant", variant}, {"method", method}});
        rows.push_back(row);
      }
    }
  }
  return rows;
}

json event_warning(const EvaluationTally& tally) {
  json rows = json::array();
  for (const std::string& method : kReportMethods) {
    if (method == "Always-Safe") continue;  // it detects nothing
    json row = {{"method", method}};
    for (const std::string& category : kReportCategories) {
      row[category] = events_json(row_of(tally.events, method + "/" + category));
    }
    row["overall"] = events_json(row_of(tally.events, method + "/overall"));
    rows.push_back(row);
  }
  return rows;
}

json false_alarms(const EvaluationTally& tally) {
  json rows = json::array();
  for (const char* method :
       {"LSRE w/o filter", "LSRE", "LSRE warning w/o filter", "LSRE warning", "Heuristic", "VLM-Only"}) {
    const FalseAlarmTally row = row_of(tally.false_alarms, method);
    const FalseAlarmSpread spread = row.spread.spread();
    rows.push_back({{"method", method},
                    {"frames", row.frames.frames()},
                    {"false_alarm_rate", row.frames.false_alarm_rate()},
                    {"drives", spread.drives},
                    {"drives_alarmed", spread.drives_alarmed},
                    {"worst_drive_rate", spread.worst_drive_rate},
                    {"by_tenth_of_drive", spread.by_tenth}});
  }
  return {{"minutes", static_cast<double>(tally.normal_drive_us) / 60e6}, {"rows", rows}};
}

json latency(const EvaluationTally& tally, const ReportContext& context) {
  long steps = 0;
  for (const auto& [micros, count] : tally.step_us) steps += count;
  return {{"engine", context.engine},
          {"steps", steps},
          {"median_ms", step_percentile_ms(tally.step_us, 0.5)},
          {"p95_ms", step_percentile_ms(tally.step_us, 0.95)},
          {"p99_ms", step_percentile_ms(tally.step_us, 0.99)},
          {"vlm_only", "not measured: the teacher here is the emulated one (no endpoint was called)"}};
}

json ablations(const EvaluationTally& tally) {
  json rows = json::array();
  for (const AblationTally& row : tally.ablations) {
    rows.push_back({{"name", row.name},
                    {"hysteresis", row.hysteresis},
                    {"accuracy", row.scenario.accuracy()},
                    {"recall", row.scenario.recall()},
                    {"normal_false_alarm_rate", row.normal.false_alarm_rate()},
                    {"event_recall", row.events.recall()},
                    {"mean_lead_s", row.events.mean_lead_s()}});
  }
  return rows;
}

/// The categories of the counterfactual and branch-check rows, in the report's
/// order: all clips first, then each scenario, then the normal drives.
std::vector<std::string> plan_row_categories() {
  std::vector<std::string> categories = {"overall"};
  categories.insert(categories.end(), kReportCategories.begin(), kReportCategories.end());
  categories.emplace_back("normal");
  return categories;
}

/// A row's counts for `category` ("overall": every category added).
template <typename Counts>
Counts counts_of(const std::map<std::string, Counts>& by_category, const std::string& category) {
  Counts sum;
  for (const auto& [name, counts] : by_category) {
    if (category == "overall" || name == category) sum += counts;
  }
  return sum;
}

double share(long part, long whole) { return whole > 0 ? static_cast<double>(part) / static_cast<double>(whole) : 0.0; }

json counterfactuals(const EvaluationTally& tally) {
  const auto mean = [](std::int64_t nano, long frames) {
    return frames > 0 ? static_cast<double>(nano) / 1e9 / static_cast<double>(frames) : 0.0;
  };
  json rows = json::array();
  for (const std::string& category : plan_row_categories()) {
    for (const CounterfactualTally& plan : tally.counterfactuals) {
      const ValueChangeCounts row = counts_of(plan.by_category, category);
      rows.push_back({{"plan", plan.plan},
                      {"category", category},
                      {"unsafe_frames", row.unsafe_frames},
                      {"safe_frames", row.safe_frames},
                      {"mean_change_unsafe", mean(row.unsafe_change_nano, row.unsafe_frames)},
                      {"mean_change_safe", mean(row.safe_change_nano, row.safe_frames)},
                      {"raised_on_unsafe", share(row.unsafe_raised, row.unsafe_frames)}});
    }
  }
  return rows;
}

/// Per category, the held action's mean tick-to-tick change of V_t on safe frames.
json value_noise(const EvaluationTally& tally) {
  json rows = json::array();
  for (const std::string& category : plan_row_categories()) {
    const ValueNoiseCounts counts = counts_of(tally.value_noise, category);
    rows.push_back({{"category", category},
                    {"ticks", counts.ticks},
                    {"mean_tick_change", counts.ticks > 0 ? static_cast<double>(counts.tick_change_nano) / 1e9 /
                                                                static_cast<double>(counts.ticks)
                                                          : 0.0}});
  }
  return rows;
}

json branch_checks(const EvaluationTally& tally) {
  json rows = json::array();
  for (const std::string& category : plan_row_categories()) {
    for (const BranchCheckTally& plan : tally.branch_checks) {
      const BranchAgreementCounts row = counts_of(plan.by_category, category);
      rows.push_back({{"plan", plan.plan},
                      {"category", category},
                      {"pairs", row.pairs},
                      {"agreement", share(row.agreed, row.pairs)},
                      {"broken_share", share(row.broken, row.pairs)},
                      {"warned_share", share(row.warned, row.pairs)}});
    }
  }
  return rows;
}

json header(const EvaluationTally& tally, const models::ModelMetadata& model, const ReportContext& context) {
  return {{"dataset", context.dataset},
          {"dataset_seeds", context.dataset_seeds},
          {"split", context.split},
          {"clips", tally.clips},
          {"frames", tally.frames},
          {"fault_frames", tally.fault_frames},
          {"model", context.model_path},
          {"model_sha256", context.model_sha256},
          {"model_source_revision", model.source_revision},
          {"model_data_hash", model.data_hash},
          {"state", std::string(model.architecture.state_classifier ? "the state classifier's g_t" : "g_t") +
                        " averaged over " + std::to_string(model.state_window) + " ticks"},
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

json build_report(const EvaluationTally& tally, const models::ModelMetadata& model, const ReportContext& context) {
  return {{"header", header(tally, model, context)},   {"frame_detection", frame_detection(tally)},
          {"event_warning", event_warning(tally)},     {"false_alarms", false_alarms(tally)},
          {"latency", latency(tally, context)},        {"ablations", ablations(tally)},
          {"counterfactuals", counterfactuals(tally)}, {"value_noise", value_noise(tally)},
          {"branch_checks", branch_checks(tally)},     {"paper", paper_figures()}};
}

json build_report(const std::vector<ClipResult>& clips, const models::ModelMetadata& model,
                  const std::vector<models::ActionPlan>& plans, const std::vector<RolloutVariant>& variants,
                  const ReportContext& context) {
  const TallySettings settings{model, plans, variants, context.lead_window_s};
  EvaluationTally tally = empty_tally(settings);
  for (const ClipResult& clip : clips) add_clip(tally, clip, settings);
  return build_report(tally, model, context);
}

}  // namespace lsre::eval
