#pragma once
// A ridge keel that freezes where it settled, before the run (the stepper is needed, so this
// lies apart from build_simulation).
#include <functional>

#include "sim/scene/setup.h"

namespace icedem::scene {

// ridge.freeze = "settled" (docs/model.md, "Freeze bonds"): the scene's ice floats alone for
// ridge.freeze_time on backend `b` (no legs, no drive, no current, starting at rest), so that
// the keel's blocks settle against each other and the consolidated layer; then every pair of
// two bodies that lies within ridge.freeze_gap freezes (freeze_settled_bonds at
// ridge.freeze_bond_strength). sim.state takes the settled positions and rotations, the bond
// states and the new bonds, and the scene's initial velocities again: the run starts at t = 0
// from there. `progress(t, t_end)` is called every 1,000 steps. Returns the bonds made (also
// added to sim.ridge.freeze_bonds and kept in sim.ridge.settled_freeze_bonds); 0 and nothing
// done unless the scene's ridge freezes where it settled.
int settle_and_freeze_keel(Simulation& sim, const SceneDesc& d, Backend b,
                           const std::function<void(double, double)>& progress = {});

}  // namespace icedem::scene
