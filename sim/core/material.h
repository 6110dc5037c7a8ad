#pragma once
// Ice material and numerical settings, and the rules that turn them into kernel parameters.
#include <span>

#include "sim/core/host_state.h"
#include "sim/physics/params.h"

namespace icedem {

struct IceMaterial {
  double density = 920.0;         // kg/m^3
  double youngs_modulus = 1.0e9;  // Pa, bond modulus E_b
  double poisson = 0.33;
  double flexural_strength = 0.85e6;    // Pa
  double compressive_strength = 2.0e6;  // Pa
  double bond_radius_ratio = 1.0;       // R_b / R
  double softening_ratio = 1.5;         // delta_f / delta_crit (paper)
  double restitution = 0.5;             // particle-particle, for contact damping
  double friction = 0.3;                // ice-ice Coulomb coefficient
  // Damping ratio of each of the bond's springs (docs/model.md, "Bond damping").
  double bond_damping_ratio = 0.05;
  // Bond strengths from the macro strengths (docs/model.md, "Bond strengths"):
  // sigma_t = tensile_factor sigma_f, tau = shear_factor sigma_c,
  // sigma_c,bond = compressive_factor sigma_c (icedem calibrate solves for the factors).
  double tensile_factor = 1.0;
  double shear_factor = 0.5;
  double compressive_factor = 1.0;
  // Crushing (docs/model.md, "Crushing"): a contact, ice-ice or ice-steel, pushes at most
  // crushing_factor x the bond's compressive peak force sigma_c,bond pi R_b^2; 0: no limit.
  double crushing_factor = 1.0;
};

struct NumericsSettings {
  double dt_safety = 0.2;      // dt = dt_safety sqrt(m / k_max)
  double dt = 0.0;             // 0: use the stable step
  double skin_fraction = 0.3;  // Verlet skin / D (docs/performance.md, "List builds": 0.1 to 0.8 measured)
  double damp_lin = 0.0;       // 1/s
  double damp_rot = 0.0;       // 1/s
  int max_neighbors = 32;      // a guard against runaway states: the list is sized by its own count
  physics::Vec3 gravity{0, 0, -9.81};
  double grid_margin = 5.0;                                // m beyond the ice's reach in plan (x and y)
  double grid_margin_z = 2.0;                              // m above and below it
  double drive_ramp = 1.0;                                 // s over which the drive speed rises from zero
  physics::BondShares bond_shares = physics::kSharesAuto;  // who computes a bond's other share
  int particle_lanes = 0;  // CUDA threads a particle in the force pass (0: auto; physics::SimParams)
  bool fused_kick = true;  // the force pass takes the next kick and drift (recomputed shares; physics::SimParams)
};

struct WaterSettings {
  bool enabled = false;
  physics::BuoyancyModel model = physics::kBuoyancyPlate;
  double level = 0.0;       // still-water level, m
  double density = 1025.0;  // kg/m^3
  double drag_cd = 0.005;   // ice-water drag coefficient (plan area)
  physics::Vec3 current{0, 0, 0};
  double heave_damping = 3.0;  // 1/s
  double roll_damping = 3.0;   // 1/s
};

// Plate ice: each particle stands for an equal share of the plate (density rho_i, thickness
// h): mass rho_i A_c h / layers with A_c = sqrt(3)/2 D^2 the plan area of one column, and it
// floats its slab of the plate (sheet builder). Sets mass, inertia, water column area and the
// drag normalisation so that a floating column feels 1/2 rho_w C_D A_c |u| u.
void apply_plate_model(physics::SimParams& p, const IceMaterial& m, double diameter, double thickness, int layers);

void apply_water(physics::SimParams& p, const WaterSettings& w);

// The dashpots that depend on the particle's mass: contact c_n, c_t (restitution), the
// bond's c for the two-particle mode of each spring, and the contact law under a compressed
// bond. Called again when the mass changes (apply_plate_model).
void apply_damping(physics::SimParams& p, const IceMaterial& m);

// The stable step (no safety factor), s: sqrt(m / k_max), or, where the bond dashpots are
// stiffer, 5 I / C_rot (rotational_damping_rate), so that the default safety 0.2 keeps
// C_rot dt / I at 1 or below (explicit damping is unstable above 2).
double critical_time_step(const physics::SimParams& p);

// C_rot / I (1/s): how fast the bond dashpots of a particle amid 12 intact bonds of the
// hexagonal packing damp its spin: shear dashpots at lever R (8 of 12 bonds' worth for a spin
// axis), bending (8) and twist (4).
double rotational_damping_rate(const physics::SimParams& p);

struct PlateInfo {
  double thickness;  // m
  int layers;
};

// Builds kernel parameters for equal spheres of diameter d. The search grid covers the
// particles' bounding box plus `grid_margin` (`grid_margin_z` vertically). With `plate`, particles carry the plate
// model's mass (see apply_plate_model); the time step follows from the final mass.
physics::SimParams make_params(const IceMaterial& m, double diameter, const NumericsSettings& n, const HostState& s,
                               const WaterSettings& water = {}, const PlateInfo* plate = nullptr);

// Ice on rigid steel (physics::steel_contact): the normal stiffness of two ice spheres in
// contact, the damping that gives the ice-ice restitution with the sphere's own mass, and the
// ice's crushing force (p.contact.crush_force; docs/model.md "Crushing").
physics::StructureParams structure_contact_params(const physics::SimParams& p, double friction);

// Floating draft of a sheet of spheres (the sphere buoyancy model): the depth below the
// sheet's top at which the submerged caps carry the weight, by bisection (m).
double sphere_sheet_draft(const HostState& s, double radius, double density_ratio);

// Far-field edge springs (docs/model.md "Boundaries"): each lateral band stands for a strip of
// ice as long as the sheet and as wide as it, so its springs add up to E h L / W. Scales each
// band particle's unit outward edge_normal to its share, 1/N for the N particles of its edge
// (particles sharing a normal form an edge), and returns the band's stiffness (N/m). With a
// given stiffness per particle (> 0), the shares stay 1 and that stiffness is returned.
double apply_edge_springs(HostState& s, const IceMaterial& m, double thickness, double length, double width,
                          double given_stiffness);

// Refits the grid to the bounding box of `s` plus `margin` in x and y and `margin_z` in z
// (host side; used at set-up). With
// `travel`, the box also covers the particles moved by each displacement in it (the sheet's
// drift over the run), so that drifting ice keeps its own cells instead of piling into the
// clamped cells of the grid's edge. The travel is cut back, all displacements by the same
// fraction, where the swept grid would hold more than `max(kSweptGridGrowth x the cells of the
// unswept grid, kSweptCellsPerParticle x particles)` cells (8 B each); the fraction of the
// travel covered is returned.
inline constexpr double kSweptGridGrowth = 4.0;
inline constexpr double kSweptCellsPerParticle = 32.0;
double fit_grid(physics::GridParams& g, const HostState& s, double cell, double margin, double margin_z,
                std::span<const physics::Vec3> travel = {});

}  // namespace icedem
