// The emulated teacher of `lsre label --teacher sim`: a stand-in for a VLM on
// simulated clips, where no VLM can be reached. It re-simulates the clip from
// its meta.json (the simulator is deterministic) and judges each key frame
// from the ground truth through a seeded error model that imitates how VLMs
// fail, not a coin flip:
//   - late recognition: a hazard far away is small in the image and missed
//     with a probability that grows with its distance;
//   - confusion: a look-alike (a yellow bus, an emergency vehicle with its
//     lights off, cones on the shoulder) or a hazard already complied with
//     is taken for a violation, more often the closer it is;
//   - occasional random errors.
// Its defaults put its per-frame accuracy near the paper's VLM-Only row.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "lsre/dataset/clip.hpp"
#include "lsre/label/teacher_judgement.hpp"
#include "lsre/sim/scenario.hpp"

namespace lsre::label {

struct EmulatedTeacherErrors {
  double miss_near_rate = 0.02;  ///< miss rate of a hazard at or nearer than miss_near_m
  double miss_far_rate = 0.4;    ///< ... rising linearly to this at miss_far_m and beyond
  double miss_near_m = 15.0;
  double miss_far_m = 80.0;
  double confusion_rate = 0.08;     ///< false alarm on a look-alike right next to the ego ...
  double confusion_range_m = 40.0;  ///< ... falling linearly to 0 at this distance
  double random_error_rate = 0.015;
  std::uint64_t seed = 7;

  [[nodiscard]] nlohmann::json to_json() const;
  /// The inverse of to_json. Throws std::runtime_error "<where>.<field>: ..."
  /// for a missing or non-numeric field, a rate outside 0..1, a distance not
  /// positive, miss_near_m not below miss_far_m, or a seed that is not a whole
  /// number from 0 up.
  [[nodiscard]] static EmulatedTeacherErrors from_json(const nlohmann::json& json, const std::string& where);
};

/// The simulator's spec of a simulated clip, from its meta.json. Throws
/// std::runtime_error naming the clip when it is not one lsre sim wrote.
[[nodiscard]] sim::ClipSpec simulated_clip_spec(const dataset::ClipMeta& clip);

class EmulatedTeacher {
 public:
  explicit EmulatedTeacher(const EmulatedTeacherErrors& errors) : errors_(errors) {}

  /// Judgements of `key_frames` of a simulated clip, in that order. Throws
  /// std::runtime_error naming the clip when it is not a simulated one, or
  /// when re-simulating it does not give its own ground truth `gt_unsafe`.
  [[nodiscard]] std::vector<TeacherJudgement> judge_clip(const dataset::ClipMeta& clip,
                                                         const std::vector<bool>& gt_unsafe,
                                                         const std::vector<int>& key_frames) const;

  [[nodiscard]] const EmulatedTeacherErrors& errors() const noexcept { return errors_; }

 private:
  EmulatedTeacherErrors errors_;
};

}  // namespace lsre::label
