#pragma once
// Particle-particle contact: linear spring-dashpot normal force (never pulling), tangential spring with
// Coulomb limit (Cundall & Strack 1979). The tangential spring is the contact history that
// is carried from step to step and across neighbour-list rebuilds (paper, step 5).
#include <algorithm>
#include <cmath>

#include "sim/physics/bond_law.h"
#include "sim/physics/params.h"
#include "sim/physics/vec.h"

namespace icedem::physics {

// Restitution of a linear spring-dashpot whose force is clipped at zero (the contact ends
// when k x + c x' = 0, i.e. x'' = 0; Schwager & Poeschel 2007, Granular Matter 9:465), for
// the damping ratio zeta = c / (2 sqrt(k m_eff)). Units of time cancel: omega_0 = 1.
inline double clipped_restitution(double zeta) {
  if (zeta <= 0.0) return 1.0;
  const double b = zeta;
  if (zeta < 1.0 - 1e-9) {  // underdamped: x = e^{-bt} sin(wt) / w
    const double w = std::sqrt(1.0 - b * b);
    const double t = std::atan2(2.0 * b * w, b * b - w * w) / w;
    return -std::exp(-b * t) * (std::cos(w * t) - (b / w) * std::sin(w * t));
  }
  const double g = std::sqrt(std::max(b * b - 1.0, 1e-18));  // overdamped: two real roots
  const double r1 = -b + g, r2 = -b - g;
  const double t = std::log(r2 / r1) / g;
  return -(r1 * std::exp(r1 * t) - r2 * std::exp(r2 * t)) / (2.0 * g);
}

// Damping ratio giving restitution e for the clipped linear spring-dashpot above (bisection;
// e falls monotonically with zeta). c = 2 zeta sqrt(k m_eff).
inline double damping_ratio_from_restitution(double e) {
  if (e >= 1.0) return 0.0;
  double lo = 0.0, hi = 1.0;
  while (clipped_restitution(hi) > e && hi < 1e6) hi *= 2.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (clipped_restitution(mid) > e ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Contact force on i from j, given equal radii R. `spring` is the stored tangential spring
// (m); it is zeroed when the spheres separate. `crushed`: the sum of the two particles'
// crushed depths (m): the spheres touch at 2R - crushed, and the normal force stops at
// p.crush_force with the excess crushed (bond_law.h, crush_excess; the result's `crush`).
// Returns force on i, torques on i and j.
ICEDEM_HD ICEDEM_INLINE BondForce contact_update(const ContactParams& p, double radius, Vec3f& spring, const Kin& a,
                                                 const Kin& b, double dt, float crushed = 0.f) {
  BondForce out{{0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, 0.f};
  const Vec3 d = b.x - a.x;
  const double dist2 = norm2(d);
  const double reach = 2.0 * radius - static_cast<double>(crushed);
  if (dist2 >= reach * reach) {
    spring = {0.f, 0.f, 0.f};
    return out;
  }
  const double dist = sqrt(dist2);
  const Vec3 n = (1.0 / dist) * d;  // from i to j
  double overlap = reach - dist;
  out.crush = static_cast<float>(0.5 * crush_excess(p.kn, p.crush_force, overlap));
  const Vec3 ra = (0.5 * dist) * n, rb = -ra;  // the contact point midway (equal spheres)
  const Vec3 vrel = (b.v + cross(b.w, rb)) - (a.v + cross(a.w, ra));
  const double vn = dot(vrel, n);
  const Vec3 vt = vrel - vn * n;
  // Normal: repulsion k delta plus dashpot, clipped at zero (a contact never pulls); the
  // force on i points along -n.
  double fn_mag = fmax(0.0, p.kn * overlap - p.damp_n * vn);
  if (p.crush_force > 0.0) fn_mag = fmin(fn_mag, p.crush_force);
  const Vec3 fn = (-fn_mag) * n;
  // Tangential spring rotated into the current tangent plane, then incremented.
  Vec3 s = to_d(spring);
  const double s0 = norm(s);
  s = s - dot(s, n) * n;
  const double s1 = norm(s);
  if (s1 > 0.0) s = (s0 / s1) * s;
  s += dt * vt;
  Vec3 ft = p.kt * s + p.damp_t * vt;  // force on i resists the relative sliding of i
  const double ft_mag = norm(ft);
  const double limit = p.friction * fn_mag;
  if (ft_mag > limit && ft_mag > 0.0) {
    // Sliding: cap the force and shrink the spring to match (no stored energy beyond the cap).
    ft = (limit / ft_mag) * ft;
    s = (1.0 / p.kt) * ft;
  }
  spring = to_f(s);
  const Vec3 fi = fn + ft;
  out.force_i = to_f(fi);
  out.torque_i = to_f(cross(ra, ft));
  out.torque_j = to_f(cross(rb, -ft));
  return out;
}

}  // namespace icedem::physics
