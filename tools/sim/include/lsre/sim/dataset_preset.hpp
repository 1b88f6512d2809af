// The datasets `lsre sim dataset --preset` makes: which clips, with which
// seeds and lengths, in which split. "paper" is the evaluation set of
// docs/architecture.md section 9; "tiny" a small one for CI. The same preset
// and first seed always give the same clips (a clip's seed is its place in the
// list), so that shards of one dataset made on many machines agree.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lsre/sim/scenario.hpp"

namespace lsre::sim {

struct PresetClip {
  ClipSpec spec;
  std::string name;   ///< its folder: "school_bus_fewshot_0003"
  std::string split;  ///< "train", "val", "test" or "unlabelled"
};

/// "school_bus/fewshot": the category splits.json and the reports group clips by.
[[nodiscard]] std::string category_name(const ClipSpec& spec);

/// "school_bus_fewshot_0003": the scenario, the variant, the index within them.
[[nodiscard]] std::string clip_name(const ClipSpec& spec, int index);

/// Every clip of `preset` ("paper" or "tiny"), seeds counted up from
/// `first_seed`. Throws std::invalid_argument for another preset.
[[nodiscard]] std::vector<PresetClip> dataset_preset_clips(const std::string& preset, std::uint64_t first_seed);

}  // namespace lsre::sim
