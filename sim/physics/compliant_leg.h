#pragma once
// A leg that is rigid, a one-degree-of-freedom mass-spring-damper along `dir` (a jackup
// leg's first bending mode seen at the ice: m u'' + c u' + k u = F . dir), or moved at a set
// velocity whatever the ice does (the loading roller and platen of the virtual laboratory).
#include "sim/physics/vec.h"

namespace icedem::physics {

enum LegMotion : int { kLegRigid = 0, kLegCompliant = 1, kLegPrescribed = 2 };

struct LegDynamics {
  double mass, stiffness, damping;  // kg, N/m, N s/m
  Vec3 dir;                         // unit direction of motion
  int compliant;                    // LegMotion
  Vec3 drive;                       // m/s, the velocity of a prescribed leg
  double preload;                   // N along dir on a compliant leg (the shear box's normal load)
};

// One step of semi-implicit Euler under the ice force F (N) on the leg and the constant
// preload P along dir (m u'' + c u' + k u = F . dir + P): the velocity first,
// then the offset with the new velocity. Both stay along dir. Rigid legs do not move; a
// prescribed leg moves at its set velocity.
ICEDEM_HD ICEDEM_INLINE void advance_leg(const LegDynamics& d, const double* F, Vec3& offset, Vec3& velocity,
                                         double dt) {
  if (d.compliant == kLegRigid) return;
  if (d.compliant == kLegPrescribed) {
    velocity = d.drive;
    offset = offset + dt * d.drive;
    return;
  }
  const Vec3 e = d.dir;
  const double u = dot(offset, e), ud = dot(velocity, e);
  const double fd = F[0] * e.x + F[1] * e.y + F[2] * e.z;
  const double a = (fd + d.preload - d.damping * ud - d.stiffness * u) / d.mass;
  const double ud1 = ud + dt * a;
  velocity = ud1 * e;
  offset = (u + dt * ud1) * e;
}

}  // namespace icedem::physics
