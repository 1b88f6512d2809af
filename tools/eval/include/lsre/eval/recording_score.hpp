// score_recording: what lsre eval can say about one of lsred's recordings,
// which has no ground truth. It compares what the monitor said on the
// vehicle (the recording's reports.csv) with what the teacher says about
// the same frames (labels.csv, after `lsre label --config`). Accuracy,
// recall, event detection, lead and false alarms need the truth and are
// not scored: the report says so.
#pragma once

#include <string>
#include <vector>

namespace lsre::eval {

struct RecordingScore {
  std::string name;      ///< the recording's folder name
  std::string triggers;  ///< "unsafe", "fault", "external", ... from meta.json
  int frames = 0;
  int fault_frames = 0;     ///< lsred reported FAULT: no judgement to compare
  int labelled_frames = 0;  ///< not FAULT, with a teacher label
  int agree = 0;            ///< the risk state (UNSAFE or not) equals the teacher's answer
  int teacher_unsafe = 0;   ///< labelled frames the teacher calls unsafe
  int missed = 0;           ///< the teacher says unsafe, the state was not UNSAFE
  int extra = 0;            ///< the state was UNSAFE, the teacher says safe
  int warned = 0;           ///< frames with the early warning on (not FAULT)
};

/// Reads `folder`'s meta.json, reports.csv and labels.csv (when there is
/// one: unlabelled recordings score frames only). Throws std::runtime_error
/// naming the file when the folder is not one of lsred's recordings or its
/// files disagree on the frame count.
[[nodiscard]] RecordingScore score_recording(const std::string& folder);

/// The report: a Markdown table, the totals, and what cannot be scored.
[[nodiscard]] std::string recordings_markdown(const std::vector<RecordingScore>& scores);
/// The same as JSON.
[[nodiscard]] std::string recordings_json(const std::vector<RecordingScore>& scores);

}  // namespace lsre::eval
