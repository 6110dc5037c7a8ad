#pragma once
// Velocity Verlet (kick-drift-kick) of one particle under its constraint flags.
#include "sim/physics/particle_flags.h"
#include "sim/physics/vec.h"

namespace icedem::physics {

// Half kick, v += dt/2 F/m and w += dt/2 T/I (h_m = dt/2m, h_i = dt/2I), under the
// particle's constraints: fixed (not integrated), vertical velocity held, or a driven
// horizontal velocity.
ICEDEM_HD ICEDEM_INLINE void half_kick(unsigned char fl, Vec3& v, Vec3& w, Vec3 f, Vec3 t, double h_m, double h_i,
                                       Vec3 drive) {
  if (!(fl & kParticleFixed)) {
    const double vz = v.z;
    v += h_m * f;
    w += h_i * t;
    if (fl & kParticleHeldZ) v.z = vz;  // vertical velocity prescribed (test supports and pins)
  }
  if (fl & kParticleDriven) {
    v.x = drive.x;
    v.y = drive.y;
  }
}

// The drift of the position over dt at velocity v. A sphere's orientation is not kept: no
// force depends on it (a bond's bending and twist are its own incremental history, from the
// two spins: bond_law_holding), and no output shows it.
ICEDEM_HD ICEDEM_INLINE void drift(Vec3& x, Vec3 v, double dt) { x += dt * v; }

}  // namespace icedem::physics
