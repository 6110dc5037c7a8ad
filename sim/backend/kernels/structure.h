#pragma once
// Kernels of the structures: a particle's contacts with the leg members of its bucket, and
// the one-thread update after every force pass that sums the step's leg loads into the load
// interval, stores a sample at the interval's end and advances compliant legs.
#include <cmath>

#include "sim/backend/kernels/views.h"
#include "sim/physics/atomic.h"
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

// Contacts of one particle with the members in its bucket (physics::steel_contact; `crush`:
// the particle's crushed depth; `grow` takes the largest crushing asked for). On record
// steps each contact adds its load on the leg (minus the force on the ice) and its moment to
// the leg's fixed-point sums (physics::atomic_add_fixed: the same total in any thread order).
ICEDEM_HD ICEDEM_INLINE void structure_force(const StructureView& s, const physics::StructureParams& sp, double radius,
                                             const Kin& a, float crush, float& grow, Vec3& ft, Vec3& tt) {
  const long long b = member_bucket(s, a.x);
  if (b < 0) return;
  for (int k = s.bucket_start[b]; k < s.bucket_start[b + 1]; ++k) {
    const physics::Member m = s.members[s.bucket_members[k]];
    const physics::MemberHit h = physics::member_contact(m, s.leg_offset[m.leg], a.x, radius);
    if (h.mode == physics::kNoContact) continue;
    const physics::SteelContact c = physics::steel_contact(sp, radius, h, a, s.leg_velocity[m.leg], crush);
    ft += c.force;
    tt += c.torque;
    grow = c.crush > grow ? c.crush : grow;
    if (s.record) {
      const Vec3 f = c.force;
      const Vec3 mo = cross(h.point - s.reference, f);
      long long* L = s.load_sums + 6 * m.leg;
      physics::atomic_add_fixed(L + 0, -f.x);
      physics::atomic_add_fixed(L + 1, -f.y);
      physics::atomic_add_fixed(L + 2, -f.z);
      physics::atomic_add_fixed(L + 3, -mo.x);
      physics::atomic_add_fixed(L + 4, -mo.y);
      physics::atomic_add_fixed(L + 5, -mo.z);
    }
  }
}

// One thread, after every force pass with legs. Reads the step's loads from the fixed-point
// sums (and zeroes them for the next step), advances compliant legs, and adds the step to the
// load interval: sums for the means, per-component maxima and minima, the largest horizontal
// force of each leg and the largest base shear and overturning moment of the rig. On `store`
// steps it writes the sample of slot `slot` (sim/core/fields.h's layout: the step's loads,
// the interval's means and extremes) and starts the next interval.
struct LegStep {
  // |(x, y)| with each product and the sum rounded on its own (no fused multiply-add on the
  // GPU, where nvcc may contract x x + y y either way round in each kernel it is inlined
  // into): the same bits in every kernel that runs a LegStep, and the CPU's (which has none).
  ICEDEM_HD static double magnitude(double x, double y) {
#if defined(__CUDA_ARCH__)
    return sqrt(__dadd_rn(__dmul_rn(x, x), __dmul_rn(y, y)));
#else
    return sqrt(x * x + y * y);
#endif
  }
  long long* load_sums;  // n_legs * 6, fixed point
  double* interval;      // (n_legs + 1) rows of fields::kLegIntervalDoubles; the last is the rig's
  double* samples;       // [slot][n_legs + 1][fields::kLegSampleDoubles]
  Vec3* leg_offset;
  Vec3* leg_velocity;
  const physics::LegDynamics* dyn;
  int n_legs, slot, store;
  double dt;
  // On the GPU this runs on one thread after every other (the fused pass's last block), so its
  // time is its chain of memory round trips: every value a leg needs (its six sums, its
  // interval row, its offset and velocity) is read into registers before anything is written,
  // so that the reads go out together rather than each after the last write (the pointers may
  // alias as far as the compiler knows). The arithmetic and its order are those of one value at
  // a time.
  ICEDEM_HD void operator()(int) const {
    namespace f = fields;
    double* rig = interval + static_cast<long long>(n_legs) * f::kLegIntervalDoubles;
    constexpr int kRigUsed = f::kRigSteps + 1;  // the rig's row: kRigShearSum ... kRigSteps
    double rg[kRigUsed];
    for (int c = 0; c < kRigUsed; ++c) rg[c] = rig[c];
    const double steps = rg[f::kRigSteps] + 1.0;
    const bool first = steps == 1.0;
    auto keep_max = [first](double& m, double v) { m = (first || v > m) ? v : m; };
    auto keep_min = [first](double& m, double v) { m = (first || v < m) ? v : m; };
    double shear_x = 0, shear_y = 0, over_x = 0, over_y = 0;
    for (int l = 0; l < n_legs; ++l) {
      long long fixed[6];
      for (int c = 0; c < 6; ++c) fixed[c] = physics::atomic_take(load_sums + 6 * l + c);
      double* iv = interval + static_cast<long long>(l) * f::kLegIntervalDoubles;
      double v[f::kLegIntervalDoubles];
      for (int c = 0; c < f::kLegIntervalDoubles; ++c) v[c] = iv[c];
      Vec3 offset = leg_offset[l], velocity = leg_velocity[l];
      const physics::LegDynamics d = dyn[l];
      double F[6];
      for (int c = 0; c < 6; ++c) F[c] = static_cast<double>(fixed[c]) / physics::kFixedScale;
      physics::advance_leg(d, F, offset, velocity, dt);
      for (int c = 0; c < 6; ++c) {
        v[f::kIntervalSum + c] += F[c];
        keep_max(v[f::kIntervalMax + c], F[c]);
        keep_min(v[f::kIntervalMin + c], F[c]);
      }
      keep_max(v[f::kIntervalMaxHorizontal], magnitude(F[0], F[1]));
      shear_x += F[0], shear_y += F[1], over_x += F[3], over_y += F[4];
      if (d.compliant != physics::kLegRigid) leg_offset[l] = offset, leg_velocity[l] = velocity;
      if (store) {
        double* o = samples + (static_cast<long long>(slot) * (n_legs + 1) + l) * f::kLegSampleDoubles;
        for (int c = 0; c < 6; ++c) {
          o[f::kSampleNow + c] = F[c];
          o[f::kSampleMean + c] = v[f::kIntervalSum + c] / steps;
          o[f::kSampleMax + c] = v[f::kIntervalMax + c];
          o[f::kSampleMin + c] = v[f::kIntervalMin + c];
        }
        o[f::kSampleOffset + 0] = offset.x;
        o[f::kSampleOffset + 1] = offset.y;
        o[f::kSampleOffset + 2] = offset.z;
        o[f::kSampleMaxHorizontal] = v[f::kIntervalMaxHorizontal];
        for (int c = 0; c < f::kLegIntervalDoubles; ++c) iv[c] = 0;
      } else {
        for (int c = 0; c < f::kLegIntervalDoubles; ++c) iv[c] = v[c];
      }
    }
    const double shear = magnitude(shear_x, shear_y), over = magnitude(over_x, over_y);
    rg[f::kRigShearSum] += shear;
    keep_max(rg[f::kRigShearMax], shear);
    rg[f::kRigOverturningSum] += over;
    keep_max(rg[f::kRigOverturningMax], over);
    rg[f::kRigSteps] = steps;
    if (store) {
      double* o = samples + (static_cast<long long>(slot) * (n_legs + 1) + n_legs) * f::kLegSampleDoubles;
      o[f::kSampleRigShearMean] = rg[f::kRigShearSum] / steps;
      o[f::kSampleRigShearMax] = rg[f::kRigShearMax];
      o[f::kSampleRigOverturningMean] = rg[f::kRigOverturningSum] / steps;
      o[f::kSampleRigOverturningMax] = rg[f::kRigOverturningMax];
      o[f::kSampleRigSteps] = steps;
      for (int c = 0; c < f::kLegIntervalDoubles; ++c) rig[c] = 0;
    } else {
      for (int c = 0; c < kRigUsed; ++c) rig[c] = rg[c];
    }
  }
};

// A LegStep left for the next KickDrift's first thread (`run` = 0: none).
struct PendingLegStep {
  LegStep leg;
  int run;
};

}  // namespace icedem::kernels
