// Dynamics: one time step of the world. The ego is a kinematic bicycle that
// keeps its lane and follows traffic (IDM); it knows no semantic rule, and
// complies only when its script says so (late, or never). Other vehicles
// follow their lanes with IDM; an emergency vehicle stuck behind the ego
// pulls out to overtake; a school bus brakes to a stop, puts its arm out and
// lights on, and leaves again, each at its scripted time.
#pragma once

#include "lsre/sim/world.hpp"

namespace lsre::sim {

/// Advances the world by `dt` seconds (the simulator uses 20 ms: the CAN rate).
void step(World& world, double dt);

/// IDM acceleration for speed `speed` toward `desired`, with a leader `gap`
/// metres ahead closing at `closing_speed` (no leader: gap = infinity), keeping `time_headway` seconds.
[[nodiscard]] double idm_acceleration(double speed, double desired, double gap, double closing_speed,
                                      double time_headway = 1.4) noexcept;

}  // namespace lsre::sim
