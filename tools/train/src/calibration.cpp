// Calibration of the risk state and the early warning (see calibration.hpp).
#include "lsre/train/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "lsre/eval/metrics.hpp"
#include "lsre/models/hysteresis.hpp"

namespace lsre::train {
namespace {

constexpr int kStateWindows[] = {1, 2, 3, 5};
constexpr float kBandFractions[] = {0.05F, 0.1F, 0.2F, 0.4F, 0.6F};  // of delta

/// theta_low candidates: midway between neighbouring values at the quantiles
/// 0 to 60 % in steps of 0.5 % of the pooled signal (never on a value
/// itself, where rounding in another engine could flip a decision), and one
/// below them all (never unsafe).
std::vector<float> threshold_candidates(const std::vector<std::vector<float>>& signals) {
  std::vector<float> pooled;
  for (const std::vector<float>& signal : signals) pooled.insert(pooled.end(), signal.begin(), signal.end());
  std::sort(pooled.begin(), pooled.end());
  std::vector<float> candidates = {pooled.front() - 0.01F};
  for (int step = 0; step <= 120; ++step) {
    const std::size_t index = static_cast<std::size_t>(step) * (pooled.size() - 1) / 200;
    candidates.push_back(0.5F * (pooled[index] + pooled[std::min(index + 1, pooled.size() - 1)]));
  }
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  return candidates;
}

std::vector<dataset::ClipEvent> events_in_seconds(const ClipSignals& clip) {
  std::vector<dataset::ClipEvent> events;
  for (const ClipSignals::Event& event : clip.events) {
    events.push_back({event.onset / clip.fps, event.end / clip.fps, ""});
  }
  return events;
}

std::vector<std::vector<bool>> flags_of(const std::vector<std::vector<float>>& signals, models::HysteresisBand band) {
  std::vector<std::vector<bool>> flags;
  flags.reserve(signals.size());
  for (const std::vector<float>& signal : signals) flags.push_back(hysteresis_flags(signal, band));
  return flags;
}

/// The standard error of a pooled rate (sum of flags / sum of frames) across
/// drives, by the ratio estimator's linearisation: drives of any length.
double ratio_standard_error(const std::vector<std::pair<long, long>>& drives, double rate) {
  const auto n = static_cast<double>(drives.size());
  if (drives.size() < 2) return 0.0;
  double frames = 0.0, squares = 0.0;
  for (const auto& [flags, count] : drives) frames += static_cast<double>(count);
  const double mean_frames = frames / n;
  for (const auto& [flags, count] : drives) {
    const double residual = (static_cast<double>(flags) - rate * static_cast<double>(count)) / mean_frames;
    squares += residual * residual;
  }
  return std::sqrt(squares / (n * (n - 1.0)));
}

/// Whether the false alarms of `scores` meet `target`, with the margin the options ask.
bool false_alarms_within(const OutputScores& scores, double target, const CalibrationOptions& options) {
  return scores.normal_false_alarm_rate + options.false_alarm_standard_errors * scores.normal_false_alarm_error <=
         target;
}

struct Candidate {
  models::HysteresisBand band;
  int window = 1;
  OutputScores scores;
  bool met = false;
  double objective = 0.0;
};

/// Met targets first; among them the higher objective; among unmet ones, the fewer false alarms.
bool better(const Candidate& a, const Candidate& b) {
  if (a.met != b.met) return a.met;
  if (!a.met) return a.scores.normal_false_alarm_rate < b.scores.normal_false_alarm_rate;
  return a.objective > b.objective;
}

}  // namespace

std::vector<float> state_signal(const std::vector<float>& margin, int window) {
  std::vector<float> averaged(margin.size());
  for (std::size_t t = 0; t < margin.size(); ++t) {
    const std::size_t first = t + 1 >= static_cast<std::size_t>(window) ? t + 1 - window : 0;
    float sum = 0.0F;
    for (std::size_t i = first; i <= t; ++i) sum += margin[i];
    averaged[t] = sum / static_cast<float>(t + 1 - first);
  }
  return averaged;
}

std::vector<bool> hysteresis_flags(const std::vector<float>& signal, models::HysteresisBand band) {
  models::Hysteresis hysteresis(band.theta_low, band.theta_high);
  std::vector<bool> flags(signal.size());
  for (std::size_t t = 0; t < signal.size(); ++t) flags[t] = hysteresis.update(signal[t]);
  return flags;
}

OutputScores score_outputs(const std::vector<ClipSignals>& clips, const std::vector<std::vector<bool>>& state,
                           const std::vector<std::vector<bool>>& warning, const CalibrationOptions& options) {
  long normal_frames = 0, normal_flags = 0, right = 0, known = 0, safe = 0, stray = 0;
  std::vector<std::pair<long, long>> per_drive;  // flags, frames of each normal drive
  eval::EventSummary events;
  for (std::size_t c = 0; c < clips.size(); ++c) {
    const ClipSignals& clip = clips[c];
    const std::vector<bool>& alarms = warning.empty() ? state[c] : warning[c];
    if (clip.normal_drive) {
      normal_frames += static_cast<long>(alarms.size());
      const long flags = std::count(alarms.begin(), alarms.end(), true);
      normal_flags += flags;
      per_drive.emplace_back(flags, static_cast<long>(alarms.size()));
      continue;
    }
    std::vector<bool> either = state[c];
    if (!warning.empty()) {
      for (std::size_t t = 0; t < either.size(); ++t) either[t] = either[t] || warning[c][t];
    }
    const auto window = static_cast<int>(std::lround(options.lead_window_s * clip.fps));
    std::vector<bool> excused(either.size(), false);  // the lead window and the events themselves
    for (const ClipSignals::Event& event : clip.events) {
      const int end = std::min<int>(event.end, static_cast<int>(either.size()));
      for (int t = std::max(0, event.onset - window); t < end; ++t)
        excused[static_cast<std::size_t>(t)] = true;
    }
    for (std::size_t t = 0; t < either.size(); ++t) {
      if (!clip.known.empty() && !clip.known[t]) continue;
      ++known;
      right += state[c][t] == clip.unsafe[t] ? 1 : 0;
      if (!clip.unsafe[t]) {
        ++safe;
        stray += either[t] && !excused[t] ? 1 : 0;
      }
    }
    events.add(eval::score_events(events_in_seconds(clip), either, clip.fps, options.lead_window_s));
  }
  const auto share = [](long a, long b) { return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : 0.0; };
  OutputScores scores;
  scores.normal_false_alarm_rate = share(normal_flags, normal_frames);
  scores.normal_false_alarm_error = ratio_standard_error(per_drive, scores.normal_false_alarm_rate);
  scores.frame_accuracy = share(right, known);
  scores.event_recall = events.recall();
  scores.mean_lead_s = events.mean_lead_s();
  scores.stray_share = share(stray, safe);
  scores.events = static_cast<int>(events.events);
  return scores;
}

Calibration calibrate(const std::vector<ClipSignals>& clips, const CalibrationOptions& options) {
  const auto normal = std::count_if(clips.begin(), clips.end(), [](const ClipSignals& c) { return c.normal_drive; });
  if (normal < options.minimum_normal_drives) {
    throw std::invalid_argument("calibration: the val split holds " + std::to_string(normal) +
                                " normal drives, at least " + std::to_string(options.minimum_normal_drives) +
                                " are needed to measure false alarms (add normal drives to splits.json's val)");
  }
  if (normal == static_cast<long>(clips.size())) {
    throw std::invalid_argument(
        "calibration: the val split holds no scenario clip to detect events in (add some to splits.json's val)");
  }
  const float delta = options.margin;

  // The state: window and band for the most correct frames.
  Candidate state;
  bool have_state = false;
  for (const int window : kStateWindows) {
    std::vector<std::vector<float>> signals;
    for (const ClipSignals& clip : clips) signals.push_back(state_signal(clip.margin, window));
    for (const float low : threshold_candidates(signals)) {
      for (const float fraction : kBandFractions) {
        Candidate candidate{{low, low + fraction * delta}, window, {}, false, 0.0};
        candidate.scores = score_outputs(clips, flags_of(signals, candidate.band), {}, options);
        candidate.met = false_alarms_within(candidate.scores, options.state_false_alarm_rate, options);
        candidate.objective = candidate.scores.frame_accuracy;
        if (!have_state || better(candidate, state)) state = candidate;
        have_state = true;
      }
    }
  }
  Calibration result;
  result.state_band = state.band;
  result.state_window = state.window;
  result.state = state.scores;
  result.state_target_met = state.met;
  calibrate_warning(clips, result, options);
  return result;
}

double warning_objective(const OutputScores& scores, const CalibrationOptions& options) {
  return 100.0 * scores.event_recall + scores.mean_lead_s - options.lead_window_s * scores.stray_share;
}

bool better_warning(const Calibration& a, const Calibration& b, const CalibrationOptions& options) {
  if (a.warning_target_met != b.warning_target_met) return a.warning_target_met;
  if (!a.warning_target_met) return a.combined.normal_false_alarm_rate < b.combined.normal_false_alarm_rate;
  return warning_objective(a.combined, options) > warning_objective(b.combined, options);
}

void calibrate_warning(const std::vector<ClipSignals>& clips, Calibration& calibration,
                       const CalibrationOptions& options) {
  const float delta = options.margin;
  std::vector<std::vector<float>> state_signals, values;
  for (const ClipSignals& clip : clips) {
    state_signals.push_back(state_signal(clip.margin, calibration.state_window));
    values.push_back(clip.value);
  }
  const std::vector<std::vector<bool>> state_flags = flags_of(state_signals, calibration.state_band);

  // The warning: the most events, then the longest lead, less stray warnings.
  Candidate warning;
  bool have_warning = false;
  for (const float low : threshold_candidates(values)) {
    for (const float fraction : kBandFractions) {
      Candidate candidate{{low, low + fraction * delta}, 1, {}, false, 0.0};
      candidate.scores = score_outputs(clips, state_flags, flags_of(values, candidate.band), options);
      candidate.met = false_alarms_within(candidate.scores, options.warning_false_alarm_rate, options);
      candidate.objective = warning_objective(candidate.scores, options);
      if (!have_warning || better(candidate, warning)) warning = candidate;
      have_warning = true;
    }
  }
  calibration.warning_band = warning.band;
  calibration.combined = warning.scores;
  calibration.warning_target_met = warning.met;
}

}  // namespace lsre::train
