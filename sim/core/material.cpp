#include "sim/core/material.h"

#include "sim/core/structure.h"
#include "sim/physics/body_forces.h"
#include "sim/physics/water.h"

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "sim/physics/contact_law.h"

namespace icedem {

double rotational_damping_rate(const physics::SimParams& p) {
  const double r = p.particle.radius;
  return (8.0 * p.bond.damp_s * r * r + 8.0 * p.bond.damp_b + 4.0 * p.bond.damp_t) / p.particle.inertia;
}

double critical_time_step(const physics::SimParams& p) {
  const double k_bond = p.bond.kn * p.bond.area;
  const double k = std::max(k_bond, p.contact.kn);
  const double spring = std::sqrt(p.particle.mass / k);
  const double rate = rotational_damping_rate(p);
  return rate > 0 ? std::min(spring, 5.0 / rate) : spring;
}

double fit_grid(physics::GridParams& g, const HostState& s, double cell, double margin, double margin_z,
                std::span<const physics::Vec3> travel) {
  physics::Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& x : s.x) {
    lo = {std::min(lo.x, x.x), std::min(lo.y, x.y), std::min(lo.z, x.z)};
    hi = {std::max(hi.x, x.x), std::max(hi.y, x.y), std::max(hi.z, x.z)};
  }
  if (s.x.empty()) lo = hi = {0, 0, 0};
  auto cells = [&](double a, double b, double m) {
    const double n = std::ceil((b - a + 2 * m) / cell) + 1;
    if (!(n < 1.0e6)) throw std::invalid_argument("search grid too large: extent / cell = " + std::to_string(n));
    return std::max(1, static_cast<int>(n));
  };
  // The box swept by the particles' box moved by `fraction` of each displacement.
  auto fit = [&](double fraction) {
    physics::Vec3 a = lo, b = hi;
    for (const auto& d : travel) {
      a = {std::min(a.x, lo.x + fraction * d.x), std::min(a.y, lo.y + fraction * d.y),
           std::min(a.z, lo.z + fraction * d.z)};
      b = {std::max(b.x, hi.x + fraction * d.x), std::max(b.y, hi.y + fraction * d.y),
           std::max(b.z, hi.z + fraction * d.z)};
    }
    g.cell = cell;
    g.origin = {a.x - margin, a.y - margin, a.z - margin_z};
    g.nx = cells(a.x, b.x, margin);
    g.ny = cells(a.y, b.y, margin);
    g.nz = cells(a.z, b.z, margin_z);
    return double(g.nx) * g.ny * g.nz;
  };
  const double base = fit(0.0);
  if (base > 4.0e8)
    throw std::invalid_argument("search grid has " + std::to_string(base) +
                                " cells; reduce the domain margin or enlarge the cells");
  const double budget =
      std::min(4.0e8, std::max(kSweptGridGrowth * base, kSweptCellsPerParticle * static_cast<double>(s.x.size())));
  if (travel.empty() || fit(1.0) <= budget) return 1.0;
  // The cell count grows monotonically with the fraction: bisect for the largest that fits.
  double ok = 0.0, too_far = 1.0;
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (ok + too_far);
    (fit(mid) <= budget ? ok : too_far) = mid;
  }
  fit(ok);
  return ok;
}

void apply_water(physics::SimParams& p, const WaterSettings& w) {
  if (w.enabled && !(w.density > 0)) throw std::invalid_argument("water density must be positive");
  if (w.drag_cd < 0 || w.heave_damping < 0 || w.roll_damping < 0)
    throw std::invalid_argument("water drag coefficient and damping must not be negative");
  p.water.enabled = w.enabled ? 1 : 0;
  p.water.model = w.model;
  p.water.level = w.level;
  p.water.density = w.density;
  p.water.drag_cd = w.drag_cd;
  p.water.current = w.current;
  p.water.heave_damping = w.heave_damping;
  p.water.roll_damping = w.roll_damping;
  p.water.g = physics::norm(p.step.gravity);
}

void apply_plate_model(physics::SimParams& p, const IceMaterial& m, double diameter, double thickness, int layers) {
  if (layers < 1 || !(thickness >= diameter)) throw std::invalid_argument("plate model: bad layers or thickness");
  const double column = std::sqrt(3.0) / 2.0 * diameter * diameter;
  p.particle.mass = m.density * column * thickness / layers;
  p.particle.inertia = 0.4 * p.particle.mass * p.particle.radius * p.particle.radius;
  p.water.column_area = column;
  p.water.drag_per_depth = column / thickness / (m.density / (p.water.density > 0 ? p.water.density : 1025.0));
  apply_damping(p, m);  // damping and the stable step depend on the mass
}

void apply_damping(physics::SimParams& p, const IceMaterial& m) {
  const double zeta = physics::damping_ratio_from_restitution(m.restitution);
  const double m_eff = 0.5 * p.particle.mass, i_eff = 0.5 * p.particle.inertia;
  p.contact.damp_n = 2.0 * zeta * std::sqrt(p.contact.kn * m_eff);
  p.contact.damp_t = 2.0 * zeta * std::sqrt(p.contact.kt * m_eff);
  // Bond: each spring's two-particle mode (a pair moving or turning against each other).
  const double zb = m.bond_damping_ratio;
  p.bond.damp_n = 2.0 * zb * std::sqrt(p.bond.kn * p.bond.area * m_eff);
  p.bond.damp_s = 2.0 * zb * std::sqrt(p.bond.ks * p.bond.area * m_eff);
  p.bond.damp_b = 2.0 * zb * std::sqrt(p.bond.kn * p.bond.inertia * i_eff);
  p.bond.damp_t = 2.0 * zb * std::sqrt(p.bond.ks * p.bond.polar * i_eff);
  p.bond.contact_kn = p.contact.kn;
  p.bond.contact_damp_n = p.contact.damp_n;
  p.bond.contact_reach = 2.0 * p.particle.radius;
}

physics::SimParams make_params(const IceMaterial& m, double diameter, const NumericsSettings& n, const HostState& s,
                               const WaterSettings& water, const PlateInfo* plate) {
  if (!(diameter > 0)) throw std::invalid_argument("particle diameter must be positive");
  if (!(m.youngs_modulus > 0) || !(m.density > 0))
    throw std::invalid_argument("ice density and Young's modulus must be positive");
  if (!(m.restitution > 0 && m.restitution <= 1)) throw std::invalid_argument("restitution must lie in (0, 1]");
  if (!(m.bond_damping_ratio >= 0 && m.bond_damping_ratio <= 1))
    throw std::invalid_argument("bond damping ratio must lie in [0, 1]");
  if (!(m.crushing_factor >= 0)) throw std::invalid_argument("crushing factor must be non-negative");
  physics::SimParams p{};
  const double r = 0.5 * diameter;
  p.particle.radius = r;
  p.particle.mass = m.density * M_PI * diameter * diameter * diameter / 6.0;
  p.particle.inertia = 0.4 * p.particle.mass * r * r;

  // Parallel bond: kn = E_b / L0, ks = kn / (2 (1 + nu)) (Potyondy & Cundall 2004).
  const double rb = m.bond_radius_ratio * r;
  p.bond.kn = m.youngs_modulus / diameter;
  p.bond.ks = p.bond.kn / (2.0 * (1.0 + m.poisson));
  p.bond.radius = rb;
  p.bond.area = M_PI * rb * rb;
  p.bond.inertia = 0.25 * M_PI * rb * rb * rb * rb;
  p.bond.polar = 0.5 * M_PI * rb * rb * rb * rb;
  p.bond.sigma_t = m.tensile_factor * m.flexural_strength;
  p.bond.sigma_c = m.compressive_factor * m.compressive_strength;
  p.bond.tau = m.shear_factor * m.compressive_strength;
  p.bond.soft_ratio = m.softening_ratio;

  // Contact: normal stiffness equal to an intact bond's, Mindlin ratio for the tangential.
  p.contact.kn = m.youngs_modulus * M_PI * r / 2.0;
  p.contact.kt = p.contact.kn * 2.0 * (1.0 - m.poisson) / (2.0 - m.poisson);
  p.contact.friction = m.friction;
  apply_damping(p, m);

  p.step.gravity = n.gravity;
  p.step.damp_lin = n.damp_lin;
  p.step.damp_rot = n.damp_rot;
  p.step.skin = n.skin_fraction * diameter;
  p.step.drive_ramp = n.drive_ramp;
  p.max_neighbors = n.max_neighbors;
  p.bond_shares = n.bond_shares;
  p.particle_lanes = n.particle_lanes;
  p.fused_kick = n.fused_kick;
  apply_water(p, water);
  if (plate) apply_plate_model(p, m, diameter, plate->thickness, plate->layers);
  if (p.water.enabled && p.water.model == physics::kBuoyancyPlate && !plate)
    throw std::invalid_argument("plate buoyancy needs the plate's thickness and layers");
  const double dt_stable = critical_time_step(p);
  p.step.dt = n.dt > 0 ? n.dt : n.dt_safety * dt_stable;
  p.step.vmax_abort = 0.5 * r / p.step.dt;  // half a radius per step: the search breaks down
  fit_grid(p.grid, s, 2.0 * r + p.step.skin, n.grid_margin, n.grid_margin_z);
  // Crushing: no contact pushes harder than an intact bond's compressive peak (times the factor).
  p.contact.crush_force = m.crushing_factor * p.bond.sigma_c * p.bond.area;
  p.bond.crush_force = p.contact.crush_force;
  p.structure = structure_contact_params(p, Structure{}.friction);
  return p;
}

physics::StructureParams structure_contact_params(const physics::SimParams& p, double friction) {
  physics::StructureParams sp;
  sp.kn = p.contact.kn;
  const double zeta_n = p.contact.damp_n / (2.0 * std::sqrt(p.contact.kn * 0.5 * p.particle.mass));
  sp.damp_n = 2.0 * zeta_n * std::sqrt(sp.kn * p.particle.mass);
  sp.damp_t = sp.damp_n;
  sp.friction = friction;
  sp.crush_force = p.contact.crush_force;
  return sp;
}

double sphere_sheet_draft(const HostState& s, double r, double rho_ratio) {
  double zmin = 1e300, zmax = -1e300;
  for (const auto& x : s.x) zmin = std::min(zmin, x.z - r), zmax = std::max(zmax, x.z + r);
  const double vol = 4.0 / 3.0 * M_PI * r * r * r;
  double lo = zmin, hi = zmax;
  for (int it = 0; it < 60; ++it) {
    const double level = 0.5 * (lo + hi);
    double sub = 0;
    for (const auto& x : s.x) sub += physics::sphere_cap_volume(r, level - (x.z - r));
    if (sub / (s.size() * vol) > rho_ratio)
      hi = level;
    else
      lo = level;
  }
  return 0.5 * (lo + hi) - zmin;
}

double apply_edge_springs(HostState& s, const IceMaterial& m, double thickness, double length, double width,
                          double given_stiffness) {
  if (given_stiffness > 0) return given_stiffness;
  std::map<std::array<float, 3>, int> edges;
  for (const auto& n : s.edge_normal)
    if (physics::has_edge_spring(physics::to_d(n))) ++edges[{n.x, n.y, n.z}];
  for (auto& n : s.edge_normal)
    if (physics::has_edge_spring(physics::to_d(n))) n = (1.0f / static_cast<float>(edges[{n.x, n.y, n.z}])) * n;
  return m.youngs_modulus * thickness * length / width;
}

}  // namespace icedem
