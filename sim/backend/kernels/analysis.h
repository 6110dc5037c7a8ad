#pragma once
// Kernels of the analysis: floes (connected components of unbroken bonds) and the jamming
// counts between legs.
#include "sim/backend/kernels/structure.h"
#include "sim/backend/kernels/views.h"
#include "sim/physics/atomic.h"

namespace icedem::kernels {

// Floes: connected components of unbroken bonds by label propagation. Every label ends as
// the smallest particle index of its component, whatever the thread order.
struct FloeInit {
  int* label;
  ICEDEM_HD void operator()(int i) const { label[i] = i; }
};
struct FloeHook {
  BondView b;
  int* label;
  int* changed;
  ICEDEM_HD void operator()(int k) const {
    if (b.broken(k)) return;
    const int i = b.bi[k], j = b.bj[k];
    const int li = label[i], lj = label[j];
    if (li == lj) return;
    const int m = li < lj ? li : lj;
    physics::atomic_min(&label[i], m);
    physics::atomic_min(&label[j], m);
    physics::atomic_min(&label[li < lj ? lj : li], m);  // hook the larger root too
    *changed = 1;
  }
};
struct FloeJump {
  int* label;
  ICEDEM_HD void operator()(int i) const {
    int l = label[i];
    while (label[l] != l && label[l] < l) l = label[l];
    physics::atomic_min(&label[i], l);
  }
};

// Jamming between legs (see JamStats): the plan-view zone between the legs, a convex
// polygon (counter-clockwise), and how close to a member counts as touching it.
struct JamZone {
  double x[kMaxLegs], y[kMaxLegs];
  int vertices;  // 0: no zone
  double reach;  // a particle touches a member within this gap, m
};

ICEDEM_HD ICEDEM_INLINE bool in_zone(const JamZone& z, double px, double py) {
  if (z.vertices < 3) return false;
  for (int k = 0; k < z.vertices; ++k) {
    const int m = (k + 1) % z.vertices;
    if ((z.x[m] - z.x[k]) * (py - z.y[k]) - (z.y[m] - z.y[k]) * (px - z.x[k]) < 0) return false;
  }
  return true;
}

// Counters written by the jam functors: [0] floes touching two or more legs, [1] their
// particles, [2] particles of the largest, [3] particles in the zone, [4] those of them
// with a broken bond.
constexpr int kJamCounters = 5;

// Per particle: the legs it touches go into its floe's leg mask, it counts towards its
// floe's size, and it is counted in the zone (and as broken ice when a bond of it broke).
struct JamMark {
  ParticleView p;
  BondView b;
  StructureView s;
  JamZone zone;
  double radius;
  const int* floe;
  int* floe_legs;
  int* floe_size;
  int* counters;
  ICEDEM_HD void operator()(int i) const {
    const Vec3 x = p.x[i];
    const int f = floe[i];
    physics::atomic_add(&floe_size[f], 1);
    if (in_zone(zone, x.x, x.y)) {
      physics::atomic_add(&counters[3], 1);
      bool broken = false;
      for_each_bond(b, i, [&](int bond, int) { broken = broken || b.broken(bond); });
      if (broken) physics::atomic_add(&counters[4], 1);
    }
    if (s.n_members == 0) return;
    const long long c = member_bucket(s, x);
    if (c < 0) return;
    int legs = 0;
    for (int k = s.bucket_start[c]; k < s.bucket_start[c + 1]; ++k) {
      const physics::Member m = s.members[s.bucket_members[k]];
      if (physics::member_contact(m, s.leg_offset[m.leg], x, radius + zone.reach).mode != physics::kNoContact)
        legs |= 1 << m.leg;
    }
    if (legs) physics::atomic_or(&floe_legs[f], legs);
  }
};

// Per floe (at its root particle): counted when it touches two or more legs.
struct JamFloes {
  const int* floe;
  const int* floe_legs;
  const int* floe_size;
  int* counters;
  ICEDEM_HD void operator()(int i) const {
    if (floe[i] != i) return;
    int legs = floe_legs[i], count = 0;
    for (; legs; legs &= legs - 1) ++count;
    if (count < 2) return;
    physics::atomic_add(&counters[0], 1);
    physics::atomic_add(&counters[1], floe_size[i]);
    physics::atomic_max(&counters[2], floe_size[i]);
  }
};

// Per particle, after JamFloes: 1 when its floe touches two legs or more (the film's highlight).
struct JamFlag {
  const int* floe;
  const int* floe_legs;
  int* jammed;
  ICEDEM_HD void operator()(int i) const {
    int legs = floe_legs[floe[i]], count = 0;
    for (; legs; legs &= legs - 1) ++count;
    jammed[i] = count >= 2;
  }
};

}  // namespace icedem::kernels
