#pragma once
// Forces on a particle that do not come from another body: gravity, the external load,
// linear and rotational velocity damping, and the far-field edge spring.
#include "sim/physics/vec.h"

namespace icedem::physics {

// Gravity, the external force and linear damping: m g + f_ext - m c_lin v.
ICEDEM_HD ICEDEM_INLINE Vec3 body_force(double mass, Vec3 gravity, Vec3 f_ext, double damp_lin, Vec3 v) {
  return mass * gravity + f_ext - (mass * damp_lin) * v;
}

// Rotational damping torque, to be subtracted: I c_rot w.
ICEDEM_HD ICEDEM_INLINE Vec3 rotational_damping(double inertia, double damp_rot, Vec3 w) {
  return (inertia * damp_rot) * w;
}

// Far-field ice beyond a lateral edge of the sheet: a spring and dashpot along the edge
// normal, from the particle's anchor. The normal's length is the particle's share w of its
// band (1/N for N particles on that edge, so that the band's springs add up to `k`): the
// particle's spring is k w, its dashpot 2 zeta sqrt(k w m). Particles without one have n = 0
// (has_edge_spring).
ICEDEM_HD ICEDEM_INLINE bool has_edge_spring(Vec3 n) { return n.x != 0.0 || n.y != 0.0 || n.z != 0.0; }
ICEDEM_HD ICEDEM_INLINE Vec3 edge_spring_force(Vec3 x, Vec3 v, Vec3 anchor, Vec3 n, double k, double zeta,
                                               double mass) {
  const double w = norm(n);
  const Vec3 e = (1.0 / w) * n;
  const double kw = k * w, c = 2.0 * zeta * sqrt(kw * mass);
  const double u = dot(x - anchor, e), un = dot(v, e);
  return (-(kw * u + c * un)) * e;
}

}  // namespace icedem::physics
