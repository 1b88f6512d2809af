// Calibration of the hysteresis (paper equation 9) on the validation clips,
// normal drives included: for each signal (V_t and g_t) and candidate
// thresholds (theta_low, theta_high), the states that Monitor's own Hysteresis would
// report are compared with the truth (theta_low from the signal's own
// quantiles, bands of 0.025 to 0.3). The choice keeps the false-alarm rate
// at or below its target and, within that, detects the most events, then
// the most frames correctly.
#pragma once

#include <string>
#include <vector>

#include "lsre/models/model_metadata.hpp"

namespace lsre::train {

struct ClipSignals {
  std::string name;
  std::vector<float> margin, value;  ///< g_t, V_t per frame
  std::vector<bool> unsafe;          ///< truth per frame (ground truth where known, else the teacher)
  std::vector<bool> known;           ///< whether `unsafe` is known per frame; empty: every frame
  double fps = 10.0;
  struct Event {
    int onset = 0;  ///< first unsafe frame
    int end = 0;    ///< one past the last
  };
  std::vector<Event> events;
};

struct CalibrationOptions {
  double target_false_alarm_rate = 0.05;  ///< share of truly safe frames flagged unsafe
  double lead_s = 3.0;                    ///< a flag up to this long before an onset detects the event
};

struct Calibration {
  models::HysteresisSignal signal = models::HysteresisSignal::value;
  float theta_low = 0.0F, theta_high = 0.0F;
  double false_alarm_rate = 0.0;
  double event_recall = 0.0;  ///< 0 when there are no events
  int events = 0;
  double frame_accuracy = 0.0;
  bool target_met = false;  ///< false: no candidate met the target; the one with the fewest false alarms
};

/// Throws std::invalid_argument when `clips` hold no safe frame.
Calibration calibrate(const std::vector<ClipSignals>& clips, const CalibrationOptions& options);

/// The scores of one signal and band on `clips` (used by calibrate and its tests).
Calibration score(const std::vector<ClipSignals>& clips, models::HysteresisSignal signal, float theta_low,
                  float theta_high, const CalibrationOptions& options);

}  // namespace lsre::train
