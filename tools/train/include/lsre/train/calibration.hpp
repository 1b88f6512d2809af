// Calibration of the two hysteresis-filtered outputs (paper equation 9 each)
// on the validation clips, with the evaluation's own definitions
// (lsre::eval metrics):
//   - the risk state watches g_t averaged over a short window. Its window
//     and band are chosen for the most correct frames of the scenario clips,
//     with at most `state_false_alarm_rate` of the normal drives' frames
//     flagged (the rate plus `false_alarm_standard_errors` of its standard
//     errors, so that the target holds on drives calibration never saw);
//   - the early warning watches V_t. Its band is chosen for the most events
//     detected (state or warning in [onset, end)), then the longest lead of
//     the unbroken warning-or-state run that reaches the detection, less the
//     share of safe scenario frames it flags outside the lead window, with at
//     most `warning_false_alarm_rate` of the normal drives' frames flagged.
// Bands are fractions of the margin delta, wide enough to filter; thresholds
// come from each signal's own quantiles, midway between neighbouring values.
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
  bool normal_drive = false;         ///< a drive with no hazard: its flags are the false alarms
  double fps = 10.0;
  struct Event {
    int onset = 0;  ///< first unsafe frame
    int end = 0;    ///< one past the last
  };
  std::vector<Event> events;
};

struct CalibrationOptions {
  double state_false_alarm_rate = 0.01;  ///< of the normal drives' frames flagged by the state
  /// Of the normal drives' frames flagged by the warning. Twice the state's:
  /// a warning asks the planner to prepare, not to act, and the product
  /// promises at most 2 % of it; on val the second percent buys 3 points of
  /// events and 0.4 s of lead (tools/train/README.md).
  double warning_false_alarm_rate = 0.02;
  /// The target must hold for the rate plus this many standard errors of
  /// it across the normal drives: false alarms come in bursts at a few
  /// look-alikes, so the val rate alone promises too little for new drives.
  double false_alarm_standard_errors = 0.0;
  double lead_window_s = 3.0;      ///< as lsre eval's --lead-window
  float margin = 1.0F;             ///< delta: bands are fractions of it
  int minimum_normal_drives = 10;  ///< fewer in val is refused: 1 % of 5 drives is noise
};

/// What the state or the warning scores on the val clips.
struct OutputScores {
  double normal_false_alarm_rate = 0.0;   ///< flagged share of the normal drives' frames
  double normal_false_alarm_error = 0.0;  ///< its standard error across the normal drives
  double frame_accuracy = 0.0;            ///< over the scenario clips' known frames
  double event_recall = 0.0;              ///< 0 when there are no events
  double mean_lead_s = 0.0;               ///< over detected events
  double stray_share = 0.0;               ///< safe scenario frames flagged outside [onset - lead window, end)
  int events = 0;
};

struct Calibration {
  models::HysteresisBand state_band;
  int state_window = 1;
  models::HysteresisBand warning_band;
  OutputScores state;               ///< the state alone
  OutputScores combined;            ///< events and lead: state or warning; false alarms: the warning alone
  bool state_target_met = false;    ///< false: no candidate met it; the one with the fewest false alarms
  bool warning_target_met = false;  ///< likewise
};

/// Throws std::invalid_argument naming what is missing: fewer normal drives
/// than the options ask, or no scenario clip.
Calibration calibrate(const std::vector<ClipSignals>& clips, const CalibrationOptions& options);

/// Chooses the warning's band alone for `calibration`'s state (window and
/// band as calibrate() chose them), from the clips' values: calibrate()'s
/// second half, run again for each rollout (horizon, discount) tried.
void calibrate_warning(const std::vector<ClipSignals>& clips, Calibration& calibration,
                       const CalibrationOptions& options);

/// What the warning's choice maximises: events first, then lead, less stray warnings.
double warning_objective(const OutputScores& scores, const CalibrationOptions& options);

/// Whether `a`'s warning is the better choice: target met first; then the
/// higher objective if met, the fewer false alarms if not.
bool better_warning(const Calibration& a, const Calibration& b, const CalibrationOptions& options);

/// g_t averaged over the last `window` frames (fewer at the start), as Monitor computes its state signal.
std::vector<float> state_signal(const std::vector<float>& margin, int window);

/// The flags of a signal through a band, as Monitor's Hysteresis gives them.
std::vector<bool> hysteresis_flags(const std::vector<float>& signal, models::HysteresisBand band);

/// The scores of given flags (per clip) on `clips`; `warning` (may be empty)
/// is or-ed with `state` for events and lead, and alone gives the false alarms.
OutputScores score_outputs(const std::vector<ClipSignals>& clips, const std::vector<std::vector<bool>>& state,
                           const std::vector<std::vector<bool>>& warning, const CalibrationOptions& options);

}  // namespace lsre::train
