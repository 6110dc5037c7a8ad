#include "sim/calibration/calibration.h"

#include <algorithm>
#include <cmath>

#include "sim/core/sheet_builder.h"

namespace icedem {

namespace {

NumericsSettings lab_numerics() {
  NumericsSettings n;
  n.gravity = {0, 0, 0};
  n.grid_margin = 1.0;
  n.grid_margin_z = 1.0;
  n.damp_lin = 5.0;  // damps the specimen's vibrations; the loading itself is quasi-static
  n.damp_rot = 5.0;
  n.drive_ramp = 0.0;
  return n;
}

struct Curve {
  double peak = 0, stiffness = 0;
};

// Loads at `speed` until the reaction has fallen below a third of its peak; the stiffness is
// the least-squares slope of reaction against displacement while the reaction is below half
// the peak, before the peak. The first `settle` of displacement (the impact of the moving
// pins, a transient) counts for neither.
template <class Reaction>
Curve load(Stepper& st, HostState& s, double speed, double max_disp, double settle, Reaction reaction) {
  const double dt = st.params().step.dt;
  const int chunk = 10;
  const long long max_steps = static_cast<long long>(max_disp / (speed * dt)) + 1;
  std::vector<double> d, f;
  Curve c;
  std::size_t at_peak = 0;
  for (long long k = 0; k < max_steps; k += chunk) {
    st.step(chunk);
    st.download(s);
    const double dk = speed * st.time();
    if (dk < settle) continue;
    d.push_back(dk);
    f.push_back(reaction(s));
    if (f.back() > c.peak) c.peak = f.back(), at_peak = f.size() - 1;
    if (c.peak > 0 && f.back() < c.peak / 3.0 && f.size() > at_peak + 2 && dk > 3.0 * settle) break;
  }
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t k = 0; k <= at_peak && k < f.size(); ++k)
    if (f[k] < 0.5 * c.peak) {
      sx += d[k], sy += f[k], sxx += d[k] * d[k], sxy += d[k] * f[k];
      ++n;
    }
  if (n >= 3) c.stiffness = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return c;
}

}  // namespace

SpecimenResult three_point_bending(const IceMaterial& m, double D, double h, Backend backend) {
  SheetSpec spec;
  spec.diameter = D;
  spec.thickness = h;
  const double span = 8.0 * h;
  spec.length = span + 2.0 * D;
  spec.width = 3.0 * D * std::sqrt(3.0) / 2.0 + 1e-9;
  HostState s;
  build_sheet(spec, s);
  double zmin = 1e9, zmax = -1e9;
  for (const auto& x : s.x) zmin = std::min(zmin, x.z), zmax = std::max(zmax, x.z);
  const double x0 = 0.5 * D + 0.5 * D, x1 = x0 + span, xm = 0.5 * (x0 + x1);
  const double speed = 0.01;
  std::vector<int> pins;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto& x = s.x[i];
    if (x.z < zmin + 1e-6 && (std::abs(x.x - x0) < 0.75 * D || std::abs(x.x - x1) < 0.75 * D))
      s.flags[i] = kParticleHeldZ;
    if (x.z > zmax - 1e-6 && std::abs(x.x - xm) < 0.75 * D) {
      s.flags[i] = kParticleHeldZ;
      s.v[i] = {0, 0, -speed};
      pins.push_back(static_cast<int>(i));
    }
  }
  const auto p = make_params(m, D, lab_numerics(), s);
  auto st = make_stepper(backend, s, p);
  HostState out = s;
  const double b = spec.width;
  // Far beyond the elastic deflection at failure, sigma L^2 / (6 E h).
  const double elastic = m.tensile_factor * m.flexural_strength * span * span / (6.0 * m.youngs_modulus * h);
  const Curve c = load(*st, out, speed, 10.0 * elastic + 0.05, 0.1 * elastic, [&](const HostState& hs) {
    double f = 0;
    for (int i : pins) f += hs.force[i].z;  // the beam pushes the pins up
    return f;
  });
  SpecimenResult r;
  r.peak_force = c.peak;
  r.strength = 3.0 * c.peak * span / (2.0 * b * h * h);
  r.modulus = c.stiffness * span * span * span / (48.0 * b * h * h * h / 12.0);
  r.particles = static_cast<int>(s.size());
  r.layers = sheet_layout(spec).layers;
  return r;
}

SpecimenResult uniaxial_compression(const IceMaterial& m, double D, double h, Backend backend) {
  SheetSpec spec;
  spec.diameter = D;
  spec.thickness = h;
  spec.length = 2.0 * h + D;
  spec.width = std::max(h, 3.0 * D * std::sqrt(3.0) / 2.0) + 1e-9;
  HostState s;
  build_sheet(spec, s);
  double xmin = 1e9, xmax = -1e9;
  for (const auto& x : s.x) xmin = std::min(xmin, x.x), xmax = std::max(xmax, x.x);
  const double speed = 0.02;
  std::vector<int> platen;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.x[i].x < xmin + 0.6 * D) s.flags[i] = kParticleFixed;
    if (s.x[i].x > xmax - 0.6 * D) {
      s.flags[i] = kParticleDriven;
      platen.push_back(static_cast<int>(i));
    }
  }
  auto p = make_params(m, D, lab_numerics(), s);
  p.step.drive_velocity = {-speed, 0, 0};
  auto st = make_stepper(backend, s, p);
  HostState out = s;
  const double len = xmax - xmin;
  const double elastic = m.compressive_strength * len / m.youngs_modulus;
  const Curve c = load(*st, out, speed, 10.0 * elastic + 0.02, 0.02 * elastic, [&](const HostState& hs) {
    double f = 0;
    for (int i : platen) f += hs.force[i].x;  // the block pushes the platen back (+x)
    return f;
  });
  SpecimenResult r;
  r.peak_force = c.peak;
  r.strength = c.peak / (spec.width * h);
  r.modulus = c.stiffness * len / (spec.width * h);
  r.particles = static_cast<int>(s.size());
  r.layers = sheet_layout(spec).layers;
  return r;
}

CalibrationResult calibrate(const IceMaterial& target, double D, double h, Backend b, double tol, int max_it) {
  CalibrationResult r;
  r.material = target;
  for (int it = 0; it < max_it; ++it) {
    CalibrationStep stp{r.material.tensile_factor, r.material.shear_factor, r.material.compressive_factor,
                        three_point_bending(r.material, D, h, b), uniaxial_compression(r.material, D, h, b)};
    r.steps.push_back(stp);
    const double ef = stp.flexural.strength / target.flexural_strength;
    const double ec = stp.compressive.strength / target.compressive_strength;
    if (std::abs(ef - 1.0) <= tol && std::abs(ec - 1.0) <= tol) {
      r.converged = true;
      return r;
    }
    if (!(ef > 0) || !(ec > 0)) return r;  // a specimen that carried nothing: report, do not divide
    // Macro strengths scale about linearly with the bond strengths (brittle bonds); the
    // compressive strength is carried by the bonds' shear and compressive strengths together.
    if (std::abs(ef - 1.0) > tol) r.material.tensile_factor /= ef;
    if (std::abs(ec - 1.0) > tol) {
      r.material.shear_factor /= ec;
      r.material.compressive_factor /= ec;
    }
  }
  return r;
}

}  // namespace icedem
