#pragma once
// Particle-particle contact: linear spring-dashpot normal force, tangential spring with
// Coulomb limit (Cundall & Strack 1979). The tangential spring is the contact history that
// is carried from step to step and across neighbour-list rebuilds (paper, step 5).
#include <cmath>

#include "sim/physics/bond_law.h"
#include "sim/physics/params.h"
#include "sim/physics/vec.h"

namespace icedem::physics {

// Damping ratio giving restitution e for a linear spring-dashpot:
// zeta = -ln e / sqrt(pi^2 + ln^2 e); c = 2 zeta sqrt(k m_eff).
inline double damping_ratio_from_restitution(double e) {
  const double l = std::log(e);
  return -l / std::sqrt(M_PI * M_PI + l * l);
}

// Contact force on i from j, given equal radii R. `spring` is the stored tangential spring
// (m); it is zeroed when the spheres separate. Returns force on i, torques on i and j.
ICEDEM_HD ICEDEM_INLINE BondForce contact_update(const ContactParams& p, double radius, Vec3f& spring, const Kin& a,
                                                 const Kin& b, double dt) {
  BondForce out{{0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}};
  const Vec3 d = b.x - a.x;
  const double dist2 = norm2(d);
  const double reach = 2.0 * radius;
  if (dist2 >= reach * reach) {
    spring = {0.f, 0.f, 0.f};
    return out;
  }
  const double dist = sqrt(dist2);
  const Vec3 n = (1.0 / dist) * d;  // from i to j
  const double overlap = reach - dist;
  const Vec3 ra = (radius - 0.5 * overlap) * n, rb = -ra;
  const Vec3 vrel = (b.v + cross(b.w, rb)) - (a.v + cross(a.w, ra));
  const double vn = dot(vrel, n);
  const Vec3 vt = vrel - vn * n;
  // Normal: repulsion k delta plus dashpot; the force on i points along -n.
  const double fn_mag = p.kn * overlap - p.damp_n * vn;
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
  const double limit = p.friction * fabs(fn_mag);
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
