// Counterfactual branches of a clip: its world simulated to a frame, then
// driven on with the ego following a plan's constant commands instead of its
// driver, and judged by the rules at every frame. The simulator's answer to
// "what if the ego braked hard here?", which `lsre eval` checks the world
// model's counterfactual rollouts against.
#pragma once

#include <limits>
#include <span>
#include <vector>

#include "lsre/sim/scenario.hpp"
#include "lsre/sim/world.hpp"

namespace lsre::sim {

/// A plan as the monitor's counterfactual plans give one: constant commands
/// from the branch on; NaN holds the command the ego had at the branch.
struct EgoPlan {
  double acceleration_command = std::numeric_limits<double>::quiet_NaN();  ///< m/s^2
  double steering_command = std::numeric_limits<double>::quiet_NaN();      ///< road-wheel angle, radians
};

/// For each frame of `branch_frames` and each plan: whether a rule is broken
/// at that frame or at any of the `horizon_frames` frames after it, the ego
/// following the plan from the branch on ([branch][plan], in the order given).
/// The clip is simulated once; each branch drives on from a copy of its world,
/// past the clip's end where the horizon reaches beyond it. Throws
/// std::invalid_argument when a branch frame is negative or not ascending.
[[nodiscard]] std::vector<std::vector<bool>> branch_outcomes(const ClipSpec& spec, double fps,
                                                             std::span<const int> branch_frames,
                                                             std::span<const EgoPlan> plans, int horizon_frames);

/// The same from `world` at frame 0 (a world made by hand, as the tests make them).
[[nodiscard]] std::vector<std::vector<bool>> branch_outcomes(World world, double fps,
                                                             std::span<const int> branch_frames,
                                                             std::span<const EgoPlan> plans, int horizon_frames);

}  // namespace lsre::sim
