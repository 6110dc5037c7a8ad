#pragma once
// The floes the ice broke into, measured on the final state of a run: connected components of
// unbroken bonds (Stepper::floe_labels), less the parent sheet. Their extent along the drift is
// the breaking length that the load period implies (L = v T); floes.csv lists each floe.
#include <string>
#include <vector>

#include "sim/core/host_state.h"

namespace icedem::io {

struct FloeSize {
  int label = 0;  // smallest particle index of the floe
  int particles = 0;
  double mass_kg = 0;
  double area_m2 = 0;   // plan area: particles x (sqrt(3)/2 D^2) / layers
  double along_m = 0;   // extent along the drift: max - min of the centres, plus D
  double across_m = 0;  // the same across the drift
  double x = 0, y = 0;  // centre of mass in plan, m
};

struct FloeSummary {
  int min_particles = 0;  // smaller pieces count as rubble, not floes
  int floes = 0;
  int rubble_pieces = 0;
  long long rubble_particles = 0;
  long long parent_particles = 0;  // the sheet still held by the drive, fixed or edge particles
  double along_mean = 0, along_median = 0, along_mass_weighted = 0;
  double across_mean = 0, area_mean = 0, largest_mass_kg = 0;
};

// Plan area a particle stands for in a sheet of `layers` layers: sqrt(3)/2 D^2 / layers.
double plan_area_per_particle(double diameter, int layers);

// The smallest floe: a piece of plan area below h^2 is rubble (at least 2 particles).
int floe_min_particles(double diameter, double thickness, int layers);

// Floes of `s` (positions and flags) from the labels. A component holding a driven or fixed
// particle, or one with a far-field edge spring, is the parent sheet and is left out.
// `drift` gives the direction of "along" (normalised here; +x when zero).
std::vector<FloeSize> measure_floes(const std::vector<int>& label, const HostState& s, double particle_mass,
                                    double diameter, int layers, physics::Vec3 drift, long long* parent_particles);

FloeSummary summarise_floes(const std::vector<FloeSize>& floes, int min_particles, long long parent_particles);

// floes.csv: one row per floe (rubble included), largest first. Returns "" or why it failed.
std::string write_floes_csv(const std::string& path, const std::vector<FloeSize>& floes);

}  // namespace icedem::io
