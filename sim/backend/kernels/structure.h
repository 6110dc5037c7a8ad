#pragma once
// Kernels of the structures: a particle's contacts with the leg members of its bucket, and
// the one-thread update that stores a load sample and advances compliant legs.
#include "sim/backend/kernels/views.h"
#include "sim/physics/compliant_leg.h"
#include "sim/physics/structure_contact.h"

namespace icedem::kernels {

// The bucket of the member grid that holds x, or -1 outside the grid.
ICEDEM_HD ICEDEM_INLINE long long member_bucket(const StructureView& s, Vec3 x) {
  const double gx = (x.x - s.grid.origin.x) / s.grid.cell, gy = (x.y - s.grid.origin.y) / s.grid.cell,
               gz = (x.z - s.grid.origin.z) / s.grid.cell;
  if (!(gx >= 0 && gy >= 0 && gz >= 0 && gx < s.grid.nx && gy < s.grid.ny && gz < s.grid.nz)) return -1;
  return physics::cell_index(s.grid, static_cast<int>(gx), static_cast<int>(gy), static_cast<int>(gz));
}

// Contacts of one particle with the members in its bucket (physics::steel_contact). On record
// steps each leg's share goes straight into this particle's entries of `loads` (no other
// thread touches them, zeroed first): the load on the leg is minus the force on the ice.
ICEDEM_HD ICEDEM_INLINE void structure_force(const StructureView& s, const physics::StructureParams& sp, double radius,
                                             int i, int n, const Kin& a, Vec3& ft, Vec3& tt) {
  if (s.record)
    for (int c = 0; c < 6 * s.n_legs; ++c) s.loads[static_cast<long long>(c) * n + i] = 0.f;
  const long long b = member_bucket(s, a.x);
  if (b < 0) return;
  for (int k = s.bucket_start[b]; k < s.bucket_start[b + 1]; ++k) {
    const physics::Member m = s.members[s.bucket_members[k]];
    const physics::MemberHit h = physics::member_contact(m, s.leg_offset[m.leg], a.x, radius);
    if (h.mode == physics::kNoContact) continue;
    const physics::SteelContact c = physics::steel_contact(sp, radius, h, a, s.leg_velocity[m.leg]);
    ft += c.force;
    tt += c.torque;
    if (s.record) {
      const Vec3 f = c.force;
      const Vec3 mo = cross(h.point - s.reference, f);
      float* L = s.loads + static_cast<long long>(m.leg) * 6 * n + i;
      L[0 * n] -= static_cast<float>(f.x);
      L[1 * n] -= static_cast<float>(f.y);
      L[2 * n] -= static_cast<float>(f.z);
      L[3 * n] -= static_cast<float>(mo.x);
      L[4 * n] -= static_cast<float>(mo.y);
      L[5 * n] -= static_cast<float>(mo.z);
    }
  }
}

// One thread: store the summed leg loads as a sample and advance compliant legs.
struct LegUpdate {
  const double* sums;  // n_legs * 6
  double* samples;     // [slot][leg][kLegSampleDoubles]: F, M, offset
  Vec3* leg_offset;
  Vec3* leg_velocity;
  const physics::LegDynamics* dyn;
  int n_legs, slot, store;
  double dt;
  ICEDEM_HD void operator()(int) const {
    for (int l = 0; l < n_legs; ++l) {
      const double* F = sums + 6 * l;
      physics::advance_leg(dyn[l], F, leg_offset[l], leg_velocity[l], dt);
      if (store) {
        double* o = samples + (static_cast<long long>(slot) * n_legs + l) * fields::kLegSampleDoubles;
        for (int c = 0; c < 6; ++c) o[c] = F[c];
        o[6] = leg_offset[l].x;
        o[7] = leg_offset[l].y;
        o[8] = leg_offset[l].z;
      }
    }
  }
};

}  // namespace icedem::kernels
