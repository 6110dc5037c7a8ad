#pragma once
// Turns a SceneDesc into the initial state, kernel parameters and stepper options.
#include "sim/backend/stepper.h"
#include "sim/scene/scene.h"

namespace icedem::scene {

struct Simulation {
  HostState state;
  physics::SimParams params;
  StepperOptions options;
  SheetLayout layout;
  double draft = 0;  // m, the sheet's initial floating draft
  double grid_travel_m = 0;        // the longest drift of the ice over the run (drive, current)
  double grid_travel_covered = 1;  // the fraction of it the search grid covers (fit_grid)
  std::vector<std::string> warnings;  // what the log and the summary should say (a leg the ice never reaches)
};

Simulation build_simulation(const SceneDesc& d);

// Drive velocity for a speed and a direction from +x (degrees).
physics::Vec3 drive_vector(double speed, double direction_deg);

// Estimated device bytes per particle (the CUDA backend's layout), for `icedem info` and the
// memory check made before allocating.
// Estimated device bytes a particle for `particles` particles (the search grid's cells are
// shared among them).
double bytes_per_particle(const physics::SimParams& p, double bonds_per_particle, int legs, double particles);

}  // namespace icedem::scene
