// The paper's metrics (section V.B), as plain functions of per-frame truth and
// flags, so that they can be checked on hand-made sequences:
//   - frame-wise: accuracy, recall and F1 (micro over frames), false-alarm
//     rate (flagged share of the safe frames);
//   - events: recall (a flag between an event's onset and its end) and lead
//     time: the onset minus the start of the unbroken run of flags that
//     reaches the detection, counted back at most `lead_window_s` before the
//     onset (a warning must last into the event; one that stopped before the
//     onset warned of nothing). Negative when the detection comes late;
//   - where false alarms fall over normal drives (which drives, which part).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "lsre/dataset/clip.hpp"

namespace lsre::eval {

struct FrameCounts {
  long true_positives = 0;
  long false_positives = 0;
  long true_negatives = 0;
  long false_negatives = 0;

  [[nodiscard]] long frames() const noexcept {
    return true_positives + false_positives + true_negatives + false_negatives;
  }
  [[nodiscard]] double accuracy() const noexcept;
  [[nodiscard]] double recall() const noexcept;  ///< of the unsafe frames; 0 when there are none
  [[nodiscard]] double precision() const noexcept;
  [[nodiscard]] double f1() const noexcept;
  [[nodiscard]] double false_alarm_rate() const noexcept;  ///< of the safe frames
  FrameCounts& operator+=(const FrameCounts& other) noexcept;
};

/// Counts `flagged` against `truth`; throws std::invalid_argument when their sizes differ.
[[nodiscard]] FrameCounts count_frames(const std::vector<bool>& truth, const std::vector<bool>& flagged);

struct EventOutcome {
  bool detected = false;              ///< a flag in [onset, end)
  std::optional<double> lead_s;       ///< onset − start of the flag run reaching the detection, for detected events
  std::optional<double> detection_s;  ///< time of the first flag in [onset, end), for detected events
};

/// The frame at time t = frame / fps belongs to [onset, end) when onset <= t < end.
[[nodiscard]] std::vector<EventOutcome> score_events(const std::vector<dataset::ClipEvent>& events,
                                                     const std::vector<bool>& flagged, double fps,
                                                     double lead_window_s);

struct EventSummary {
  long events = 0;
  long detected = 0;
  std::int64_t lead_sum_us = 0;  ///< whole microseconds: sums that add up exactly in any order

  [[nodiscard]] double recall() const noexcept;
  [[nodiscard]] double mean_lead_s() const noexcept;  ///< over detected events; 0 when none
  void add(const std::vector<EventOutcome>& outcomes) noexcept;
  EventSummary& operator+=(const EventSummary& other) noexcept;
};

/// Where the flags of normal drives (every frame safe) fall.
struct FalseAlarmSpread {
  static constexpr int kParts = 10;
  long drives = 0;
  long drives_alarmed = 0;        ///< drives with at least one flag
  double worst_drive_rate = 0.0;  ///< the highest flagged share of one drive
  /// Flagged share of the frames in each tenth of a drive's length: a model that drifts over a long drive
  /// alarms more in the late tenths.
  std::array<double, kParts> by_tenth{};
};

/// The counts behind a FalseAlarmSpread, drive by drive; they add up.
struct DriveSpreadCounts {
  long drives = 0;
  long drives_alarmed = 0;
  double worst_drive_rate = 0.0;
  std::array<long, FalseAlarmSpread::kParts> flagged_by_tenth{};
  std::array<long, FalseAlarmSpread::kParts> frames_by_tenth{};

  void add_drive(const std::vector<bool>& flags) noexcept;
  DriveSpreadCounts& operator+=(const DriveSpreadCounts& other) noexcept;
  [[nodiscard]] FalseAlarmSpread spread() const noexcept;
};

/// The spread of `drives`' flags (one vector of flags per normal drive).
[[nodiscard]] FalseAlarmSpread false_alarm_spread(const std::vector<std::vector<bool>>& drives) noexcept;

}  // namespace lsre::eval
