// branch_outcomes (see plan_branch.hpp).
#include "lsre/sim/plan_branch.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "frame_clock.hpp"
#include "lsre/sim/dynamics.hpp"
#include "lsre/sim/rules.hpp"

namespace lsre::sim {
namespace {

void step_frame(World& world, const FrameClock& clock) {
  for (int i = 0; i < clock.steps_per_frame; ++i) step(world, clock.dt);
}

/// Whether a rule is broken now or within `horizon_frames` frames, `world`
/// (a copy) driven on with `plan`.
bool broken_within(World world, const EgoPlan& plan, int horizon_frames, const FrameClock& clock) {
  world.ego.episodes.clear();  // the branch's plan holds to its horizon
  world.ego.plan_from_episode = false;
  const Ego& ego = world.ego;
  world.ego.plan =
      EgoCommands{std::isnan(plan.acceleration_command) ? ego.acceleration_command : plan.acceleration_command,
                  std::isnan(plan.steering_command) ? ego.steering_command : plan.steering_command};
  if (judge(world).unsafe) return true;
  for (int frame = 0; frame < horizon_frames; ++frame) {
    step_frame(world, clock);
    if (judge(world).unsafe) return true;
  }
  return false;
}

}  // namespace

std::vector<std::vector<bool>> branch_outcomes(const ClipSpec& spec, double fps, std::span<const int> branch_frames,
                                               std::span<const EgoPlan> plans, int horizon_frames) {
  return branch_outcomes(build_world(spec), fps, branch_frames, plans, horizon_frames);
}

std::vector<std::vector<bool>> branch_outcomes(World world, double fps, std::span<const int> branch_frames,
                                               std::span<const EgoPlan> plans, int horizon_frames) {
  for (std::size_t i = 0; i < branch_frames.size(); ++i) {
    if (branch_frames[i] < 0 || (i > 0 && branch_frames[i] <= branch_frames[i - 1])) {
      throw std::invalid_argument("branch_outcomes: branch frame " + std::to_string(branch_frames[i]) +
                                  " is negative or not after the one before");
    }
  }
  const FrameClock clock = frame_clock(fps);
  std::vector<std::vector<bool>> outcomes;
  int frame = 0;
  for (const int branch : branch_frames) {
    for (; frame < branch; ++frame) step_frame(world, clock);
    std::vector<bool>& row = outcomes.emplace_back();
    for (const EgoPlan& plan : plans) row.push_back(broken_within(world, plan, horizon_frames, clock));
  }
  return outcomes;
}

}  // namespace lsre::sim
