#include "sim/scene/setup.h"

#include "sim/core/material.h"
#include "sim/core/structure.h"
#include "sim/physics/structure_contact.h"
#include "sim/scene/scene_toml.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace icedem::scene {

physics::Vec3 drive_vector(double speed, double direction_deg) {
  const double a = direction_deg * M_PI / 180.0;
  return {speed * std::cos(a), speed * std::sin(a), 0.0};
}

std::vector<physics::Vec3> ice_travels(const SceneDesc& d) {
  std::vector<physics::Vec3> speeds{drive_vector(d.drive.speed, d.drive.direction_deg),
                                    d.water.enabled ? d.water.current : physics::Vec3{}, d.sheet.initial_velocity};
  for (const TimelineEvent& e : d.timeline) {
    if (e.set_drive) speeds.push_back(drive_vector(e.drive_speed, e.drive_direction_deg));
    if (e.set_current && d.water.enabled) speeds.push_back(e.current);
  }
  std::vector<physics::Vec3> travel;
  for (const physics::Vec3& u : speeds)
    if (physics::norm(u) > 0) travel.push_back(d.time.duration * u);
  return travel;
}

Simulation build_simulation_checked(const SceneDesc& d);

// Errors found while building (impossible combinations) name the scene file.
Simulation build_simulation(const SceneDesc& d) {
  try {
    return build_simulation_checked(d);
  } catch (const std::invalid_argument& e) {
    throw SceneError(d.source + ": " + e.what());
  }
}

// Memory this machine can give now (MemAvailable), bytes; 0 when unknown.
static double available_memory() {
  std::FILE* f = std::fopen("/proc/meminfo", "r");
  if (!f) return 0;
  char line[256];
  double kb = 0;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "MemAvailable: %lf kB", &kb) == 1) break;
  std::fclose(f);
  return kb * 1024.0;
}

// Host bytes a particle while the sheet is built and bonded: the state (about 200 B), up to 12
// bonds of about 60 B each with their states, and the builder's grid and sort arrays.
constexpr double kHostBytesPerParticle = 1200.0;

// Refuses, before any allocation, a sheet this machine cannot hold.
static void check_host_memory(const SheetSpec& spec) {
  const SheetLayout l = sheet_layout(spec);
  const double n = static_cast<double>(l.nx) * l.ny * l.layers;
  const double need = n * kHostBytesPerParticle, have = available_memory();
  if (have > 0 && need > 0.8 * have) {
    char b[320];
    std::snprintf(b, sizeof b,
                  "keys 'sheet.length', 'sheet.width', 'sheet.particle_diameter': about %.3g particles need about "
                  "%.3g GB of memory to build, and %.3g GB are available; reduce the sheet or enlarge the particles",
                  n, need / 1e9, have / 1e9);
    throw std::invalid_argument(b);
  }
}

// A leg the ice cannot meet in this run: above or below the ice, or further downstream (along
// the drift, drive.direction_deg) than the ice drifts in the scene's duration. Returns the
// warning ("" when the ice can reach it).
static std::string unreachable_leg(const SceneDesc& d, const LegSpec& leg, const Structure& st, double draft) {
  const double drift = d.drive.direction_deg * M_PI / 180.0, ax = std::cos(drift), ay = std::sin(drift);
  const auto along = [&](const physics::Vec3& p) { return ax * p.x + ay * p.y; };
  double zlo = 1e300, zhi = -1e300, xlo = 1e300, rmax = 0;
  for (const auto& m : st.members) {
    if (st.legs[m.leg].name != leg.name) continue;
    zlo = std::min({zlo, m.a.z - m.r0, m.b.z - m.r1});
    zhi = std::max({zhi, m.a.z + m.r0, m.b.z + m.r1});
    xlo = std::min({xlo, along(m.a) - m.r0, along(m.b) - m.r1});
    rmax = std::max({rmax, m.r0, m.r1});
  }
  const double ice_lo = d.water.level - draft - 0.5 * d.sheet.spec.thickness;
  const double ice_hi = d.water.level - draft + 1.5 * d.sheet.spec.thickness;
  char b[320];
  if (zhi < ice_lo || zlo > ice_hi) {
    std::snprintf(b, sizeof b,
                  "leg '%s' spans z %.3g .. %.3g m, clear of the ice (%.3g .. %.3g m): no load will act on it",
                  leg.name.c_str(), zlo, zhi, ice_lo, ice_hi);
    return b;
  }
  double speed = std::max({d.drive.speed, physics::norm(d.water.enabled ? d.water.current : physics::Vec3{}),
                           physics::norm(d.sheet.initial_velocity)});
  for (const auto& e : d.timeline) {
    if (e.set_drive) speed = std::max(speed, e.drive_speed);
    if (e.set_current && d.water.enabled) speed = std::max(speed, physics::norm(e.current));
  }
  double sheet_front = -1e300;  // the sheet's downstream-most corner
  for (const physics::Vec3& c : sheet_corners(d.sheet.spec)) sheet_front = std::max(sheet_front, along(c));
  const double front = sheet_front + speed * d.time.duration;
  if (xlo > front + rmax) {
    std::snprintf(b, sizeof b,
                  "leg '%s' starts at x = %.4g m along the drift (%.4g deg); the ice front reaches at most x = %.4g m "
                  "in %.4g s: no load will act on it",
                  leg.name.c_str(), xlo, d.drive.direction_deg, front, d.time.duration);
    return b;
  }
  return "";
}

Simulation build_simulation_checked(const SceneDesc& d) {
  Simulation sim;
  SheetSpec spec = d.sheet.spec;
  sim.layout = sheet_layout(spec);
  check_host_memory(spec);
  const double ratio = d.ice.density / d.water.density;
  spec.origin.z = 0.0;
  build_sheet(spec, sim.state);
  if (d.sheet.floes.enabled) sim.floes = break_into_floes(spec, d.sheet.floes, 0, sim.state);
  if (d.water.enabled)
    sim.draft = d.water.model == physics::kBuoyancyPlate
                    ? ratio * spec.thickness
                    : sphere_sheet_draft(sim.state, 0.5 * spec.diameter, ratio) +
                          (0.5 * (spec.thickness - (sim.layout.layers - 1) * spec.diameter * std::sqrt(2.0 / 3.0)) -
                           0.5 * spec.diameter);
  if (d.ridge.spec.enabled)
    sim.ridge = add_ridge(spec, d.ridge.spec, d.water.enabled ? sim.draft : ratio * spec.thickness,
                          !d.water.enabled || d.water.model == physics::kBuoyancyPlate, sim.state);
  if (d.water.enabled) {
    const double shift = d.water.level - sim.draft;
    for (auto& x : sim.state.x) x.z += shift;
    // A floe thinner than the sheet floats higher by its missing draft (ratio x the missing layers).
    if (!sim.floes.thinner_by.empty())
      for (std::size_t i = 0; i < sim.state.size(); ++i) sim.state.x[i].z += ratio * sim.floes.thinner_by[i];
  }
  mark_boundaries(spec, {d.drive.band, d.boundaries.edge_band}, 0, sim.state);
  for (auto& v : sim.state.v) v = d.sheet.initial_velocity;
  const PlateInfo plate{spec.thickness, sim.layout.layers};
  const bool plate_model = d.water.model == physics::kBuoyancyPlate;
  sim.params = make_params(d.ice, spec.diameter, d.numerics, sim.state, d.water, plate_model ? &plate : nullptr);
  {
    const double steps = d.time.duration / sim.params.step.dt;
    if (!(steps <= 1e12))
      throw std::invalid_argument("keys 'time.duration' and 'time.dt': " + std::to_string(d.time.duration) +
                                  " s at dt = " + std::to_string(sim.params.step.dt) + " s is more than 1e12 steps");
  }
  if (d.time.dt > 0) {
    const double limit = 0.5 * critical_time_step(sim.params);
    if (d.time.dt > limit)
      throw std::invalid_argument("key 'time.dt': " + std::to_string(d.time.dt) +
                                  " s is above the stability limit 0.5 sqrt(m/k) = " + std::to_string(limit) +
                                  " s for this ice and particle size");
  }
  auto& st = sim.params.step;
  st.drive_velocity = drive_vector(d.drive.speed, d.drive.direction_deg);
  // The grid covers where the ice can go during the run.
  const std::vector<physics::Vec3> travel = ice_travels(d);
  sim.grid_travel_covered = fit_grid(sim.params.grid, sim.state, sim.params.grid.cell, d.numerics.grid_margin,
                                     d.numerics.grid_margin_z, travel);
  sim.grid_travel_m = 0;
  for (const auto& t : travel) sim.grid_travel_m = std::max(sim.grid_travel_m, physics::norm(t));
  if (d.boundaries.edge_band > 0) {
    st.edge_stiffness =
        apply_edge_springs(sim.state, d.ice, spec.thickness, spec.length, spec.width, d.boundaries.edge_stiffness);
    st.edge_damping_ratio = d.boundaries.edge_damping_ratio;
  }
  sim.options.structure = d.structure;
  sim.params.structure = structure_contact_params(sim.params, d.structure.friction);
  check_legs_clear_of_ice(d.structure, sim.state, 0.5 * spec.diameter);
  for (const auto& leg : d.structure.legs)
    if (const std::string w = unreachable_leg(d, leg, d.structure, sim.draft); !w.empty()) sim.warnings.push_back(w);
  sim.options.sample_every = std::max(1, static_cast<int>(std::lround(d.output.load_interval / st.dt)));
  return sim;
}

}  // namespace icedem::scene
