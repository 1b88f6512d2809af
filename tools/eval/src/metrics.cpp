// The paper's metrics (see metrics.hpp).
#include "lsre/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace lsre::eval {
namespace {

double share(long part, long whole) noexcept {
  return whole > 0 ? static_cast<double>(part) / static_cast<double>(whole) : 0.0;
}

}  // namespace

double FrameCounts::accuracy() const noexcept { return share(true_positives + true_negatives, frames()); }
double FrameCounts::recall() const noexcept { return share(true_positives, true_positives + false_negatives); }
double FrameCounts::precision() const noexcept { return share(true_positives, true_positives + false_positives); }
double FrameCounts::false_alarm_rate() const noexcept {
  return share(false_positives, false_positives + true_negatives);
}
double FrameCounts::f1() const noexcept {
  const double p = precision();
  const double r = recall();
  return p + r > 0.0 ? 2.0 * p * r / (p + r) : 0.0;
}

FrameCounts& FrameCounts::operator+=(const FrameCounts& other) noexcept {
  true_positives += other.true_positives;
  false_positives += other.false_positives;
  true_negatives += other.true_negatives;
  false_negatives += other.false_negatives;
  return *this;
}

FrameCounts count_frames(const std::vector<bool>& truth, const std::vector<bool>& flagged) {
  if (truth.size() != flagged.size()) {
    throw std::invalid_argument("count_frames: " + std::to_string(truth.size()) + " true labels, " +
                                std::to_string(flagged.size()) + " flags");
  }
  FrameCounts counts;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (truth[i]) {
      ++(flagged[i] ? counts.true_positives : counts.false_negatives);
    } else {
      ++(flagged[i] ? counts.false_positives : counts.true_negatives);
    }
  }
  return counts;
}

std::vector<EventOutcome> score_events(const std::vector<dataset::ClipEvent>& events, const std::vector<bool>& flagged,
                                       double fps, double lead_window_s) {
  std::vector<EventOutcome> outcomes;
  // Frame times are compared with a small tolerance: onsets are written as frame / fps.
  constexpr double kEpsilon = 1e-6;
  const auto time_of = [fps](std::size_t frame) { return static_cast<double>(frame) / fps; };
  for (const dataset::ClipEvent& event : events) {
    EventOutcome outcome;
    // The detection: the first flag between the onset and the end.
    std::size_t detection = 0;
    while (detection < flagged.size() && (time_of(detection) + kEpsilon < event.onset_s || !flagged[detection])) {
      ++detection;
    }
    if (detection < flagged.size() && time_of(detection) + kEpsilon < event.end_s) {
      outcome.detected = true;
      // Its warning starts where the unbroken run of flags leading to it
      // starts, at most lead_window_s before the onset: a flag that stopped
      // before the onset warned of nothing.
      std::size_t start = detection;
      while (start > 0 && flagged[start - 1] && time_of(start - 1) + kEpsilon >= event.onset_s - lead_window_s) {
        --start;
      }
      outcome.lead_s = event.onset_s - time_of(start);
      outcome.detection_s = time_of(detection);
    }
    outcomes.push_back(outcome);
  }
  return outcomes;
}

double EventSummary::recall() const noexcept { return share(detected, events); }
double EventSummary::mean_lead_s() const noexcept {
  return detected > 0 ? static_cast<double>(lead_sum_us) / 1e6 / static_cast<double>(detected) : 0.0;
}

void EventSummary::add(const std::vector<EventOutcome>& outcomes) noexcept {
  for (const EventOutcome& outcome : outcomes) {
    ++events;
    if (!outcome.detected) continue;
    ++detected;
    lead_sum_us += std::llround(*outcome.lead_s * 1e6);
  }
}

EventSummary& EventSummary::operator+=(const EventSummary& other) noexcept {
  events += other.events;
  detected += other.detected;
  lead_sum_us += other.lead_sum_us;
  return *this;
}

void DriveSpreadCounts::add_drive(const std::vector<bool>& flags) noexcept {
  constexpr int kParts = FalseAlarmSpread::kParts;
  const auto length = static_cast<long>(flags.size());
  long count = 0;
  for (long i = 0; i < length; ++i) {
    const auto part = static_cast<std::size_t>(i * kParts / length);
    ++frames_by_tenth[part];
    if (flags[static_cast<std::size_t>(i)]) ++flagged_by_tenth[part], ++count;
  }
  ++drives;
  drives_alarmed += count > 0 ? 1 : 0;
  worst_drive_rate = std::max(worst_drive_rate, share(count, length));
}

DriveSpreadCounts& DriveSpreadCounts::operator+=(const DriveSpreadCounts& other) noexcept {
  drives += other.drives;
  drives_alarmed += other.drives_alarmed;
  worst_drive_rate = std::max(worst_drive_rate, other.worst_drive_rate);
  for (std::size_t part = 0; part < flagged_by_tenth.size(); ++part) {
    flagged_by_tenth[part] += other.flagged_by_tenth[part];
    frames_by_tenth[part] += other.frames_by_tenth[part];
  }
  return *this;
}

FalseAlarmSpread DriveSpreadCounts::spread() const noexcept {
  FalseAlarmSpread spread;
  spread.drives = drives;
  spread.drives_alarmed = drives_alarmed;
  spread.worst_drive_rate = worst_drive_rate;
  for (std::size_t part = 0; part < spread.by_tenth.size(); ++part) {
    spread.by_tenth[part] = share(flagged_by_tenth[part], frames_by_tenth[part]);
  }
  return spread;
}

FalseAlarmSpread false_alarm_spread(const std::vector<std::vector<bool>>& drives) noexcept {
  DriveSpreadCounts counts;
  for (const std::vector<bool>& drive : drives) counts.add_drive(drive);
  return counts.spread();
}

}  // namespace lsre::eval
