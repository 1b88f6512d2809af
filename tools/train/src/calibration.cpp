// Hysteresis calibration (see calibration.hpp).
#include "lsre/train/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lsre/models/hysteresis.hpp"

namespace lsre::train {

Calibration score(const std::vector<ClipSignals>& clips, models::HysteresisSignal signal, float theta_low,
                  float theta_high, const CalibrationOptions& options) {
  long safe = 0, false_alarms = 0, right = 0, frames = 0, events = 0, detected = 0;
  for (const ClipSignals& clip : clips) {
    const std::vector<float>& values = signal == models::HysteresisSignal::value ? clip.value : clip.margin;
    models::Hysteresis hysteresis(theta_low, theta_high);
    std::vector<bool> flagged(values.size());
    for (std::size_t t = 0; t < values.size(); ++t) {
      flagged[t] = hysteresis.update(values[t]);
      if (!clip.known.empty() && !clip.known[t]) continue;  // no truth: neither right nor a false alarm
      ++frames;
      right += flagged[t] == clip.unsafe[t] ? 1 : 0;
      if (!clip.unsafe[t]) {
        ++safe;
        false_alarms += flagged[t] ? 1 : 0;
      }
    }
    for (const ClipSignals::Event& event : clip.events) {
      ++events;
      const int lead_frames = static_cast<int>(std::lround(options.lead_s * clip.fps));
      const auto last = std::min(static_cast<std::size_t>(std::max(0, event.end)), flagged.size());
      const auto first = std::min(static_cast<std::size_t>(std::max(0, event.onset - lead_frames)), last);
      detected += std::any_of(flagged.begin() + static_cast<std::ptrdiff_t>(first),
                              flagged.begin() + static_cast<std::ptrdiff_t>(last), [](bool f) { return f; })
                      ? 1
                      : 0;
    }
  }
  Calibration result;
  result.signal = signal;
  result.theta_low = theta_low;
  result.theta_high = theta_high;
  result.false_alarm_rate = safe > 0 ? static_cast<double>(false_alarms) / static_cast<double>(safe) : 0.0;
  result.events = static_cast<int>(events);
  result.event_recall = events > 0 ? static_cast<double>(detected) / static_cast<double>(events) : 0.0;
  result.frame_accuracy = frames > 0 ? static_cast<double>(right) / static_cast<double>(frames) : 0.0;
  result.target_met = result.false_alarm_rate <= options.target_false_alarm_rate;
  return result;
}

namespace {

/// theta_low candidates from the signal's own distribution: midway between
/// neighbouring values at the quantiles 0 to 60 % in steps of 0.25 % (never
/// on a value itself, where rounding in another engine could flip a
/// decision), and one below them all (never unsafe).
std::vector<float> threshold_candidates(const std::vector<ClipSignals>& clips, models::HysteresisSignal signal) {
  std::vector<float> pooled;
  for (const ClipSignals& clip : clips) {
    const std::vector<float>& values = signal == models::HysteresisSignal::value ? clip.value : clip.margin;
    pooled.insert(pooled.end(), values.begin(), values.end());
  }
  std::sort(pooled.begin(), pooled.end());
  std::vector<float> candidates = {pooled.front() - 0.01F};
  for (int step = 0; step <= 240; ++step) {
    const std::size_t index = static_cast<std::size_t>(step) * (pooled.size() - 1) / 400;
    candidates.push_back(0.5F * (pooled[index] + pooled[std::min(index + 1, pooled.size() - 1)]));
  }
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  return candidates;
}

}  // namespace

Calibration calibrate(const std::vector<ClipSignals>& clips, const CalibrationOptions& options) {
  const bool any_safe = std::any_of(clips.begin(), clips.end(), [](const ClipSignals& clip) {
    return std::find(clip.unsafe.begin(), clip.unsafe.end(), false) != clip.unsafe.end();
  });
  if (!any_safe) throw std::invalid_argument("calibration: the validation clips hold no safe frame");
  const auto better = [](const Calibration& a, const Calibration& b) {
    if (a.target_met != b.target_met) return a.target_met;
    if (!a.target_met) return a.false_alarm_rate < b.false_alarm_rate;
    if (a.event_recall != b.event_recall) return a.event_recall > b.event_recall;
    return a.frame_accuracy > b.frame_accuracy;
  };
  Calibration best;
  bool have = false;
  for (const auto signal : {models::HysteresisSignal::value, models::HysteresisSignal::margin}) {
    for (const float theta_low : threshold_candidates(clips, signal)) {
      for (const float band : {0.025F, 0.05F, 0.1F, 0.2F, 0.3F}) {
        const Calibration candidate = score(clips, signal, theta_low, theta_low + band, options);
        if (!have || better(candidate, best)) {
          best = candidate;
          have = true;
        }
      }
    }
  }
  return best;
}

}  // namespace lsre::train
