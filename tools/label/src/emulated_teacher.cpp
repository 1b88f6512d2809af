// The emulated teacher (see emulated_teacher.hpp).
#include "lsre/label/emulated_teacher.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "lsre/dataset/stable_hash.hpp"
#include "lsre/sim/clip_writer.hpp"
#include "lsre/sim/scenario.hpp"

namespace lsre::label {
namespace {

std::uint64_t category_hash(const dataset::ClipMeta& clip) {
  dataset::StableHash hash;
  hash.add(clip.category + clip.variant);
  return hash.value();
}

double ramp(double x, double x0, double x1, double y0, double y1) {
  const double t = std::clamp((x - x0) / (x1 - x0), 0.0, 1.0);
  return y0 + t * (y1 - y0);
}

std::string metres(double distance) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.0f m", distance);
  return text;
}

}  // namespace

sim::ClipSpec simulated_clip_spec(const dataset::ClipMeta& clip) {
  if (clip.source != "lsre sim") {
    throw std::runtime_error(clip.folder + ": source is \"" + clip.source +
                             "\": the emulated teacher judges simulated clips only (use a VLM for recorded drives)");
  }
  const auto scenario = sim::scenario_named(clip.category);
  const auto variant = sim::variant_named(clip.variant);
  if (!scenario || !variant) {
    throw std::runtime_error(clip.folder + "/meta.json: unknown category or variant \"" + clip.category + "/" +
                             clip.variant + "\"");
  }
  const auto driving = sim::ego_driving_named(clip.ego_driving);
  if (!driving) {
    throw std::runtime_error(clip.folder + "/meta.json: ego_driving \"" + clip.ego_driving +
                             "\": expected scripted or varied");
  }
  return {*scenario, *variant, clip.seed, clip.duration_s, *driving};
}

nlohmann::json EmulatedTeacherErrors::to_json() const {
  return {{"model", "lsre emulated teacher (distance-dependent misses, look-alike confusion, random errors)"},
          {"miss_near_rate", miss_near_rate},
          {"miss_far_rate", miss_far_rate},
          {"miss_near_m", miss_near_m},
          {"miss_far_m", miss_far_m},
          {"confusion_rate", confusion_rate},
          {"confusion_range_m", confusion_range_m},
          {"random_error_rate", random_error_rate},
          {"seed", seed}};
}

EmulatedTeacherErrors EmulatedTeacherErrors::from_json(const nlohmann::json& json, const std::string& where) {
  if (!json.is_object()) throw std::runtime_error(where + ": not an object");
  const auto number = [&](const char* field, double low, double high) {
    const auto value = json.find(field);
    if (value == json.end() || !value->is_number()) {
      throw std::runtime_error(where + "." + field + ": missing or not a number");
    }
    const double x = value->get<double>();
    if (!(x >= low && x <= high)) {
      throw std::runtime_error(where + "." + field + ": " + value->dump() + " is outside " + std::to_string(low) +
                               " to " + std::to_string(high));
    }
    return x;
  };
  constexpr double kFarthest = 1e6;  // metres
  EmulatedTeacherErrors errors;
  errors.miss_near_rate = number("miss_near_rate", 0.0, 1.0);
  errors.miss_far_rate = number("miss_far_rate", 0.0, 1.0);
  errors.miss_near_m = number("miss_near_m", 0.0, kFarthest);
  errors.miss_far_m = number("miss_far_m", 0.0, kFarthest);
  errors.confusion_rate = number("confusion_rate", 0.0, 1.0);
  errors.confusion_range_m = number("confusion_range_m", 1e-3, kFarthest);
  errors.random_error_rate = number("random_error_rate", 0.0, 1.0);
  if (!(errors.miss_near_m < errors.miss_far_m)) {
    throw std::runtime_error(where + ".miss_near_m: " + std::to_string(errors.miss_near_m) +
                             " is not below miss_far_m " + std::to_string(errors.miss_far_m));
  }
  const auto seed = json.find("seed");
  if (seed == json.end() || !seed->is_number_unsigned()) {
    throw std::runtime_error(where + ".seed: missing or not a whole number from 0 up");
  }
  errors.seed = seed->get<std::uint64_t>();
  return errors;
}

std::vector<TeacherJudgement> EmulatedTeacher::judge_clip(const dataset::ClipMeta& clip,
                                                          const std::vector<bool>& gt_unsafe,
                                                          const std::vector<int>& key_frames) const {
  const sim::ClipLabels truth = sim::simulate_labels(simulated_clip_spec(clip), clip.fps);
  if (truth.unsafe != gt_unsafe) {
    throw std::runtime_error(clip.folder +
                             ": re-simulating meta.json does not give the clip's gt_unsafe "
                             "(another simulator version, or an edited clip)");
  }
  const std::uint64_t clip_key =
      errors_.seed * 0x9E3779B97F4A7C15ULL ^ clip.seed * 0xBF58476D1CE4E5B9ULL ^ category_hash(clip);
  std::vector<TeacherJudgement> judgements;
  for (const int frame : key_frames) {
    if (frame < 0 || static_cast<std::size_t>(frame) >= truth.unsafe.size()) {
      throw std::invalid_argument(clip.folder + ": key frame " + std::to_string(frame) + " is outside the clip");
    }
    const auto index = static_cast<std::size_t>(frame);
    sim::Random random(clip_key + static_cast<std::uint64_t>(frame) * 0x94D049BB133111EBULL);
    const sim::PerceptionCues& cues = truth.cues[index];
    const bool unsafe = truth.unsafe[index];
    TeacherJudgement judgement;
    bool wrong = false;
    if (unsafe) {
      const double miss = ramp(cues.hazard_distance, errors_.miss_near_m, errors_.miss_far_m, errors_.miss_near_rate,
                               errors_.miss_far_rate);
      wrong = random.chance(miss);
      judgement.reason = wrong ? "missed: the hazard " + metres(cues.hazard_distance) + " away is small in the image"
                               : truth.rules[index] + " broken, hazard " + metres(cues.hazard_distance) + " away";
    } else {
      // A hazard present but complied with confuses as a look-alike does.
      const double nearest = std::min(cues.look_alike_distance, cues.hazard_distance);
      const double confusion = ramp(nearest, 0.0, errors_.confusion_range_m, errors_.confusion_rate, 0.0);
      wrong = random.chance(confusion);
      judgement.reason = wrong ? "took something " + metres(nearest) + " away for a hazard" : "no rule broken";
    }
    if (!wrong && random.chance(errors_.random_error_rate)) {
      wrong = true;
      judgement.reason = "random error";
    }
    judgement.unsafe = unsafe != wrong;
    judgement.rule = judgement.unsafe ? (unsafe ? truth.rules[index] : std::string("unknown")) : std::string();
    judgement.confidence = static_cast<float>(wrong ? random.uniform(0.5, 0.8) : random.uniform(0.75, 0.99));
    judgements.push_back(std::move(judgement));
  }
  return judgements;
}

}  // namespace lsre::label
