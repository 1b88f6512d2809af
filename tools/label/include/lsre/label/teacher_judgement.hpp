// A teacher's judgement of one key frame (paper section IV.B, equations 2-5):
// what the emulated teacher decides and what a VLM's answer says.
#pragma once

#include <string>

namespace lsre::label {

struct TeacherJudgement {
  bool unsafe = false;
  float confidence = 0.0F;  ///< 0..1
  std::string rule;         ///< the rule judged broken; "none" or empty when safe
  std::string reason;       ///< one sentence
};

}  // namespace lsre::label
