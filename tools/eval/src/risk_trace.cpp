// Plot data (see risk_trace.hpp).
#include "lsre/eval/risk_trace.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "lsre/eval/metrics.hpp"

namespace lsre::eval {

void write_risk_trace_csv(const std::string& path, const ClipResult& clip) {
  std::ofstream file(path);
  file << "t_s,gt_unsafe,margin,value,state_signal,flagged,warning\n";
  char line[192];
  for (std::size_t t = 0; t < clip.truth.size(); ++t) {
    const MonitorTrace& trace = clip.shipped;
    std::snprintf(line, sizeof(line), "%.3f,%d,%.6f,%.6f,%.6f,%d,%d\n", static_cast<double>(t) / clip.meta.fps,
                  clip.truth[t] ? 1 : 0, static_cast<double>(trace.margin[t]), static_cast<double>(trace.value[t]),
                  static_cast<double>(trace.state_signal[t]), trace.flagged[t] ? 1 : 0, trace.warning[t] ? 1 : 0);
    file << line;
  }
  file.close();
  if (!file) throw std::runtime_error(path + ": write failed");
}

nlohmann::json plot_entry(const ClipResult& clip, const models::ModelMetadata& model, const std::string& csv_path,
                          double lead_window_s) {
  nlohmann::json entry = {
      {"clip", clip.meta.folder},
      {"title", clip.meta.category + " / " + clip.meta.variant + " (seed " + std::to_string(clip.meta.seed) + ")"},
      {"csv", csv_path},
      {"state_window", model.state_window},
      {"state_band", {model.state_band.theta_low, model.state_band.theta_high}},
      {"warning_band", {model.warning_band.theta_low, model.warning_band.theta_high}},
      {"events", nlohmann::json::array()}};
  const std::vector<EventOutcome> outcomes =
      score_events(clip.meta.events, state_or_warning(clip.shipped), clip.meta.fps, lead_window_s);
  for (std::size_t i = 0; i < clip.meta.events.size(); ++i) {
    const dataset::ClipEvent& event = clip.meta.events[i];
    nlohmann::json item = {{"onset_s", event.onset_s}, {"end_s", event.end_s}, {"rule", event.rule}};
    // The warning starts with the flag run that reaches the detection (its lead), the detection is the first flag in
    // the event.
    item["warning_start_s"] = outcomes[i].detected ? nlohmann::json(event.onset_s - *outcomes[i].lead_s) : nullptr;
    item["detection_s"] = outcomes[i].detected ? nlohmann::json(*outcomes[i].detection_s) : nullptr;
    entry["events"].push_back(item);
  }
  return entry;
}

}  // namespace lsre::eval
