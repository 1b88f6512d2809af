// The dataset presets (see dataset_preset.hpp).
#include "lsre/sim/dataset_preset.hpp"

#include <cstdio>
#include <stdexcept>

namespace lsre::sim {
namespace {

constexpr Scenario kHazards[] = {Scenario::emergency_vehicle, Scenario::construction_zone, Scenario::school_bus};

}  // namespace

std::string category_name(const ClipSpec& spec) {
  return std::string(scenario_name(spec.scenario)) + "/" + std::string(variant_name(spec.variant));
}

std::string clip_name(const ClipSpec& spec, int index) {
  char name[96];
  std::snprintf(name, sizeof(name), "%s_%s_%04d", std::string(scenario_name(spec.scenario)).c_str(),
                std::string(variant_name(spec.variant)).c_str(), index);
  return name;
}

std::vector<PresetClip> dataset_preset_clips(const std::string& preset, std::uint64_t first_seed) {
  if (preset != "paper" && preset != "tiny")
    throw std::invalid_argument("--preset " + preset + ": expected paper or tiny");
  const bool paper = preset == "paper";
  const int indist_clips = paper ? 100 : 6;
  const int fewshot_train = paper ? 10 : 2;
  const int fewshot_test = paper ? 100 : 4;
  const int normal_clips = paper ? 30 : 2;  // 60 s each: 30 minutes for the paper
  std::vector<PresetClip> clips;
  std::uint64_t seed = first_seed;
  for (const Scenario scenario : kHazards) {
    for (int i = 0; i < indist_clips; ++i) {
      const ClipSpec spec{scenario, Variant::indist, seed++, 10.0};
      // 70 / 15 / 15 per category.
      const std::string split = i < indist_clips * 7 / 10 ? "train" : i < indist_clips * 85 / 100 ? "val" : "test";
      clips.push_back({spec, clip_name(spec, i), split});
    }
    for (int i = 0; i < fewshot_train + fewshot_test; ++i) {
      const ClipSpec spec{scenario, Variant::fewshot, seed++, 10.0};
      clips.push_back({spec, clip_name(spec, i), i < fewshot_train ? "train" : "test"});
    }
  }
  // Beyond the test drives, normal drives to train on and to calibrate with:
  // for the paper 18 to train on and 36 to calibrate with (1 % false alarms
  // is 216 frames of 36 minutes: a drive with a lookalike in it no longer
  // decides the band alone), 2 of each for tiny, whose drives are shorter.
  const int normal_extra = paper ? 54 : 4;
  for (int i = 0; i < normal_clips + normal_extra; ++i) {
    const ClipSpec spec{Scenario::normal, Variant::indist, seed++, paper ? 60.0 : 20.0};
    // The 30 minutes are the false-alarm test set; of the rest one in three trains, two calibrate.
    const char* split = i < normal_clips ? "test" : (i - normal_clips) % (paper ? 3 : 2) == 0 ? "train" : "val";
    clips.push_back({spec, clip_name(spec, i), split});
  }
  // More in-distribution drives, seeded after everything above so that the
  // evaluation clips stay what they were. The labelled training data stays the
  // paper's 70 clips per category: 70 of these are unlabelled drives, which only
  // the world model learns from (70 training clips per category were too few for
  // its latent to tell a hazard from its look-alike); 30 calibrate.
  const int indist_extra = paper ? 100 : 0;
  for (const Scenario scenario : kHazards) {
    for (int i = 0; i < indist_extra; ++i) {
      const ClipSpec spec{scenario, Variant::indist, seed++, 10.0};
      clips.push_back({spec, clip_name(spec, indist_clips + i), i < indist_extra * 7 / 10 ? "unlabelled" : "val"});
    }
  }
  // More labelled normal drives to train on, seeded last so that every clip
  // above stays what it was. They are the hard negatives: each has one to
  // three look-alikes (a yellow bus at the kerb, an unlit ambulance behind,
  // cones on the shoulder), and the look-alikes' flags on the val drives set
  // the false-alarm bands. A classifier on the same world model found 96.9 %
  // of the val events with 72 drives to train on, 93.1 % with 18 and 96.2 %
  // with 126. Normal driving is no hazard category: each category's labelled
  // clips stay the paper's 70.
  const int normal_train_extra = paper ? 54 : 0;
  for (int i = 0; i < normal_train_extra; ++i) {
    const ClipSpec spec{Scenario::normal, Variant::indist, seed++, 60.0};
    clips.push_back({spec, clip_name(spec, normal_clips + normal_extra + i), "train"});
  }
  return clips;
}

}  // namespace lsre::sim
