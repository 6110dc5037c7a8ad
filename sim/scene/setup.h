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
  double draft = 0;                   // m, the sheet's initial floating draft
  double grid_travel_m = 0;           // the longest drift of the ice over the run (drive, current)
  double grid_travel_covered = 1;     // the fraction of it the search grid covers (fit_grid)
  std::vector<std::string> warnings;  // what the log and the summary should say (a leg the ice never reaches)
  // The broken region's floes ([sheet.floes]); floes = 0 when the sheet is level ice only.
  FloeFieldResult floes;
  RidgeResult ridge;  // the ridge's particles ([ridge]); all zero without one
};

Simulation build_simulation(const SceneDesc& d);

// Drive velocity for a speed and a direction from +x (degrees).
physics::Vec3 drive_vector(double speed, double direction_deg);

// Where the ice can drift over the run: the scene's duration times each speed that moves it
// (the drive, the current, the sheet's initial velocity, and the timeline's drives and
// currents, each as if it held for the whole run: a bound). Zero speeds are left out.
std::vector<physics::Vec3> ice_travels(const SceneDesc& d);

}  // namespace icedem::scene
