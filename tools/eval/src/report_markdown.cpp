// The evaluation report as Markdown (see report.hpp).
#include <cstdio>
#include <string>

#include "lsre/eval/report.hpp"

namespace lsre::eval {
namespace {

using nlohmann::json;

std::string percent(double share) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f %%", 100.0 * share);
  return text;
}

std::string number(double value, const char* format) {
  char text[48];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

std::string paper_pair(const json& paper, const std::string& key, const char* format_a, const char* format_b) {
  if (!paper.contains(key)) return "—";
  return number(paper[key][0].get<double>(), format_a) + " / " + number(paper[key][1].get<double>(), format_b);
}

std::string category_name(const std::string& category) {
  if (category == "emergency_vehicle") return "emergency vehicle";
  if (category == "construction_zone") return "construction zone";
  if (category == "school_bus") return "school bus";
  return category;
}

void header_section(std::string& out, const json& h) {
  out += "# lsre evaluation\n\n";
  out += "| | |\n|---|---|\n";
  out += "| dataset | `" + h["dataset"].get<std::string>() + "` (" + h["dataset_seeds"].get<std::string>() +
         "), split " + h["split"].get<std::string>() + ": " + std::to_string(h["clips"].get<long>()) + " clips, " +
         std::to_string(h["frames"].get<long>()) + " frames, " + std::to_string(h["fault_frames"].get<long>()) +
         " of them FAULT (flagged; left out of the counterfactual means) |\n";
  out += "| model | `" + h["model"].get<std::string>() + "`, sha256 `" + h["model_sha256"].get<std::string>() +
         "`, source revision `" + h["model_source_revision"].get<std::string>() + "` |\n";
  const json& state = h["state_band"];
  const json& warning = h["warning_band"];
  out += "| LSRE risk state (Table I) | " + h["state"].get<std::string>() + " with hysteresis [" +
         number(state[0].get<double>(), "%.4f") + ", " + number(state[1].get<double>(), "%.4f") + "] |\n";
  out += "| LSRE early warning | " + h["warning"].get<std::string>() + " with hysteresis [" +
         number(warning[0].get<double>(), "%.4f") + ", " + number(warning[1].get<double>(), "%.4f") +
         "], rollout K = " + std::to_string(h["horizon"].get<int>()) +
         ", gamma = " + number(h["gamma"].get<double>(), "%.2f") +
         "; Table II detects events with the state or the "
         "warning |\n";
  std::string rig;
  for (const json& fov : h["rig_horizontal_fov_deg"])
    rig += (rig.empty() ? "" : " / ") + number(fov.get<double>(), "%.0f");
  out += "| camera rig | horizontal fields of view " + rig + " degrees (front / left / right / rear) |\n";
  out += "| VLM-Only | " + h["teacher"].get<std::string>() + ", asked on every frame |\n";
  out += "| Heuristic | " + h["heuristic"].get<std::string>() + " |\n";
  out += "| lead-time window | flags up to " + number(h["lead_window_s"].get<double>(), "%.1f") +
         " s before an onset count as early warnings |\n";
  out += "| run | " + h["engine"].get<std::string>() + ", " + std::to_string(h["threads"].get<int>()) + " threads, " +
         number(h["seconds"].get<double>(), "%.0f") + " s |\n\n";
}

void frame_section(std::string& out, const json& rows, const json& paper) {
  out += "## Table I: frame-wise detection (test clips; paper: accuracy / recall in %)\n\n";
  out += "| category | variant | method | frames | accuracy | recall | false alarms | F1 | paper |\n";
  out += "|---|---|---|---|---|---|---|---|---|\n";
  for (const json& row : rows) {
    const std::string key = row["category"].get<std::string>() + "/" + row["variant"].get<std::string>() + "/" +
                            row["method"].get<std::string>();
    const bool lsre = row["method"] == "LSRE";
    const auto bold = [&](const std::string& text) { return lsre ? "**" + text + "**" : text; };
    out += "| " + category_name(row["category"]) + " | " + row["variant"].get<std::string>() + " | " +
           row["method"].get<std::string>() + " | " + std::to_string(row["frames"].get<long>()) + " | " +
           bold(percent(row["accuracy"])) + " | " + bold(percent(row["recall"])) + " | " +
           percent(row["false_alarm_rate"]) + " | " + number(row["f1"].get<double>(), "%.3f") + " | " +
           paper_pair(paper["frame_detection"], key, "%.1f", "%.1f") + " |\n";
  }
  out += "\n";
}

void event_section(std::string& out, const json& rows, const json& paper, double window_s) {
  out += "## Table II: event early warning (recall / mean lead time; paper in brackets, lead in ms)\n\n";
  out +=
      "An event is detected when a flag falls between its onset and its end. Lead time is the onset minus the "
      "start of the unbroken run of flags that reaches the detection, counted back at most " +
      number(window_s, "%.1f") + " s before the onset (negative: detected late).\n\n";
  out += "| method | emergency vehicle | construction zone | school bus | overall |\n|---|---|---|---|---|\n";
  for (const json& row : rows) {
    const std::string method = row["method"];
    out += "| " + method;
    for (const char* category : {"emergency_vehicle", "construction_zone", "school_bus", "overall"}) {
      const json& cell = row[category];
      out += " | " + percent(cell["recall"]) + " / " + number(1000.0 * cell["mean_lead_s"].get<double>(), "%.0f ms") +
             " (" + std::to_string(cell["events"].get<long>()) + " events) [" +
             paper_pair(paper["event_warning"], method + "/" + category, "%.1f %%", "%.0f ms") + "]";
    }
    out += " |\n";
  }
  out += "\n";
}

void false_alarm_section(std::string& out, const json& section, const json& paper) {
  out += "## Table III: false alarms in normal driving (" + number(section["minutes"].get<double>(), "%.0f") +
         " minutes)\n\n| method | frames | false-alarm rate | drives with an alarm | worst drive | paper |\n"
         "|---|---|---|---|---|---|\n";
  for (const json& row : section["rows"]) {
    const std::string method = row["method"];
    const json& figures = paper["false_alarms"];
    out += "| " + method + " | " + std::to_string(row["frames"].get<long>()) + " | " +
           percent(row["false_alarm_rate"]) + " | " + std::to_string(row["drives_alarmed"].get<long>()) + " of " +
           std::to_string(row["drives"].get<long>()) + " | " + percent(row["worst_drive_rate"]) + " | " +
           (figures.contains(method) ? number(figures[method].get<double>(), "%.2f %%") : "—") + " |\n";
  }
  out += "\nAlong the drives (does a long drive drift?), the false-alarm rate in each tenth of a drive:\n\n";
  out += "| method | 1st | 2nd | 3rd | 4th | 5th | 6th | 7th | 8th | 9th | 10th |\n";
  out += "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& row : section["rows"]) {
    out += "| " + row["method"].get<std::string>();
    for (const json& rate : row["by_tenth_of_drive"]) out += " | " + percent(rate);
    out += " |\n";
  }
  out += "\n";
}

void latency_section(std::string& out, const json& latency, const json& paper) {
  out += "## Table IV: latency per step\n\n| method | engine | median | p95 | paper median / p95 |\n";
  out += "|---|---|---|---|---|\n";
  out += "| LSRE | " + latency["engine"].get<std::string>() + ", " + std::to_string(latency["steps"].get<long>()) +
         " steps | " + number(latency["median_ms"].get<double>(), "%.2f ms") + " | " +
         number(latency["p95_ms"].get<double>(), "%.2f ms") + " | " +
         paper_pair(paper["latency"], "LSRE", "%.2f ms", "%.2f ms") + " (GV100) |\n";
  out += "| VLM-Only | " + latency["vlm_only"].get<std::string>() + " | — | — | " +
         paper_pair(paper["latency"], "VLM-Only", "%.0f ms", "%.0f ms") + " (cloud API) |\n\n";
}

void ablation_section(std::string& out, const json& rows) {
  out += "## Ablations (scenario test clips; false alarms on the normal drives)\n\n";
  out += "| flagged signal | hysteresis | accuracy | recall | false alarms (normal) | event recall | mean lead |\n";
  out += "|---|---|---|---|---|---|---|\n";
  for (const json& row : rows) {
    out += "| " + row["name"].get<std::string>() + " | " + (row["hysteresis"].get<bool>() ? "on" : "off") + " | " +
           percent(row["accuracy"]) + " | " + percent(row["recall"]) + " | " + percent(row["normal_false_alarm_rate"]) +
           " | " + percent(row["event_recall"]) + " | " + number(1000.0 * row["mean_lead_s"].get<double>(), "%.0f ms") +
           " |\n";
  }
  out += "\n";
}

void counterfactual_section(std::string& out, const json& rows, const json& noise) {
  out += "## Counterfactual rollouts: V of each plan minus V of the held action\n\n";
  out +=
      "| category | plan | mean change on unsafe frames | on safe frames | unsafe frames where the plan raises V |\n";
  out += "|---|---|---|---|---|\n";
  for (const json& row : rows) {
    const bool any_unsafe = row["unsafe_frames"].get<long>() > 0;
    out += "| " + row["category"].get<std::string>() + " | " + row["plan"].get<std::string>() + " | " +
           (any_unsafe ? number(row["mean_change_unsafe"].get<double>(), "%+.4f") : "-") + " | " +
           number(row["mean_change_safe"].get<double>(), "%+.4f") + " | " +
           (any_unsafe ? percent(row["raised_on_unsafe"]) : "-") + " |\n";
  }
  out +=
      "\nThe noise a change is read against: how far the held action's V moves from one tick to the next "
      "on safe frames (mean |V_t - V_{t-1}|):";
  // Appended piece by piece: GCC 12 at -O3 warns (-Wrestrict, wrongly) on " " + std::string temporaries.
  for (const json& row : noise) {
    out += ' ';
    out += row["category"].get<std::string>();
    out += ' ';
    out += number(row["mean_tick_change"].get<double>(), "%.4f");
    out += &row == &noise.back() ? '.' : ',';
  }
  out += "\n\n";
}

void branch_check_section(std::string& out, const json& rows, int horizon) {
  out += "## The plans against the simulator: V below the warning band's centre, against a rule broken within " +
         std::to_string(horizon) + " frames of the branch with the ego following the plan\n\n";
  out += "| category | plan | branches | agreement | rule broken | V says unsafe |\n";
  out += "|---|---|---|---|---|---|\n";
  for (const json& row : rows) {
    out += "| " + row["category"].get<std::string>() + " | " + row["plan"].get<std::string>() + " | " +
           std::to_string(row["pairs"].get<long>()) + " | " + percent(row["agreement"]) + " | " +
           percent(row["broken_share"]) + " | " + percent(row["warned_share"]) + " |\n";
  }
  out += "\n";
}

}  // namespace

std::string report_markdown(const json& report) {
  std::string out;
  header_section(out, report["header"]);
  frame_section(out, report["frame_detection"], report["paper"]);
  event_section(out, report["event_warning"], report["paper"], report["header"]["lead_window_s"].get<double>());
  false_alarm_section(out, report["false_alarms"], report["paper"]);
  latency_section(out, report["latency"], report["paper"]);
  ablation_section(out, report["ablations"]);
  counterfactual_section(out, report["counterfactuals"], report["value_noise"]);
  branch_check_section(out, report["branch_checks"], report["header"]["horizon"].get<int>());
  return out;
}

}  // namespace lsre::eval
