#pragma once
// The step's loops as trivially copyable functors over raw device (or host) pointers.
// One source for both backends: cpu::Exec runs them in an OpenMP loop, cuda::Exec as
// kernels. Each functor body handles one element (particle, bond or neighbour slot).
#include <type_traits>

#include "sim/physics/atomic.h"
#include "sim/physics/bond_law.h"
#include "sim/physics/cell_grid.h"
#include "sim/physics/contact_law.h"
#include "sim/physics/params.h"
#include "sim/physics/structure_contact.h"
#include "sim/physics/water.h"

namespace icedem::kernels {

using physics::BondForce;
using physics::BondState;
using physics::Kin;
using physics::Quat;
using physics::Vec3;
using physics::Vec3f;

struct ParticleView {
  Vec3 *x, *v, *w, *f, *t;
  Vec3f* x_ref;                // position at the last neighbour build
  const Vec3* f_ext;
  Quat* q;
  const unsigned char* flags;
  const float* slab_lo;        // plate buoyancy slab below / above the centre, m
  const float* slab_hi;
  const Vec3* anchor;          // far-field edge spring anchor
  const Vec3f* edge_normal;    // unit direction of the edge spring, zero when none
  int n;
};

constexpr int kMaxLegs = 8;

// Leg members bucketed in a uniform 3-D grid so that a particle tests only the members
// whose (inflated) bounding boxes overlap its bucket.
struct StructureView {
  const physics::Member* members;
  const int* bucket_start;  // nb + 1
  const int* bucket_members;
  physics::GridParams grid;
  const Vec3* leg_offset;    // rigid displacement of each leg (compliant legs)
  const Vec3* leg_velocity;
  float* loads;              // [leg * 6 + c][particle]: F (3) and M about `reference` (3) on legs (summed in double)
  Vec3 reference;
  int n_members;
  int n_legs;
  int record;
};

// What a bond's owner computed for the particle at its other end: force and torque on j.
struct PartnerLoad {
  Vec3f force;
  Vec3f torque;
};

// Per-bond data on the device is held field by field (structure of arrays): field c of
// bond k at [c * n + k], so that a warp's loads coalesce whatever bond each lane is at.
constexpr int kStateFields = 9;    // shear (3), bend (3), twist, rn_max, rs_max
constexpr int kPartnerFields = 6;  // force (3), torque (3)

// Bonds (i < j, sorted by i). Each bond is computed once a step, by its owner i, which
// updates the state in place and leaves j's share in `partner`; j gathers it afterwards
// (BondGather). Bonds owned by i are [own_start[i], own_start[i + 1]); `in_bond` lists, row
// by row (CSR over `in_start`), the bonds whose j is the particle, in bond order.
struct BondView {
  const int* bi;
  const int* bj;
  const double* rest;
  float* state;           // kStateFields x n
  unsigned char* status;  // BondStatus per bond
  float* partner;         // kPartnerFields x n
  const int* own_start;   // n + 1
  const int* in_start;    // n + 1
  const int* in_bond;
  int n;

  ICEDEM_HD BondState load(int k) const {
    const float* f = state + k;
    BondState s;
    s.shear = Vec3f{f[0], f[n], f[2 * n]};
    s.bend = Vec3f{f[3 * n], f[4 * n], f[5 * n]};
    s.twist = f[6 * n];
    s.rn_max = f[7 * n];
    s.rs_max = f[8 * n];
    s.status = status[k];
    return s;
  }
  ICEDEM_HD void store(int k, const BondState& s) const {
    float* f = state + k;
    f[0] = s.shear.x;
    f[n] = s.shear.y;
    f[2 * n] = s.shear.z;
    f[3 * n] = s.bend.x;
    f[4 * n] = s.bend.y;
    f[5 * n] = s.bend.z;
    f[6 * n] = s.twist;
    f[7 * n] = s.rn_max;
    f[8 * n] = s.rs_max;
    status[k] = s.status;
  }
  ICEDEM_HD bool broken(int k) const { return status[k] == physics::kBondBroken; }
  ICEDEM_HD void store_partner(int k, const PartnerLoad& l) const {
    float* f = partner + k;
    f[0] = l.force.x;
    f[n] = l.force.y;
    f[2 * n] = l.force.z;
    f[3 * n] = l.torque.x;
    f[4 * n] = l.torque.y;
    f[5 * n] = l.torque.z;
  }
  ICEDEM_HD PartnerLoad load_partner(int k) const {
    const float* f = partner + k;
    return {Vec3f{f[0], f[n], f[2 * n]}, Vec3f{f[3 * n], f[4 * n], f[5 * n]}};
  }
};

// Visits every bond of particle i, owned ones first: visit(bond, other particle).
template <class Visit>
ICEDEM_HD ICEDEM_INLINE void for_each_bond(const BondView& b, int i, Visit&& visit) {
  for (int k = b.own_start[i]; k < b.own_start[i + 1]; ++k) visit(k, b.bj[k]);
  for (int r = b.in_start[i]; r < b.in_start[i + 1]; ++r) visit(b.in_bond[r], b.bi[b.in_bond[r]]);
}

// Half neighbour list of the paper (Table 1) over the unbonded pairs: row i holds the j > i
// within the cut-off that share no bond with i (bonded pairs interact through their bond,
// and through a contact once it has broken). Tangential contact histories are per slot,
// double-buffered like the bond states; the reverse rows give each particle the slots
// where it is L_n, so that it can compute those pairs itself.
struct NeighborView {
  unsigned* cell_key;    // per particle, then sorted
  int* sorted_id;
  int* cell_start;       // I_p^min per cell (Fig. 7b), -1 when empty
  int* cell_end;         // I_p^max + 1 per cell
  int* n_jgi;            // count of neighbours j > i
  int* s_jgi;            // n + 1 entries: s_jgi[i + 1] = sum_{m <= i} n_jgi[m] (eq. 2)
  int* l_p;              // L_p[I_list] = i
  int* l_n;              // L_n[I_list] = j
  const Vec3f* spring;   // tangential contact history per slot, read
  Vec3f* spring_next;    // written by the slot's owner (L_p)
  int* rev_count;        // per particle: slots where it is L_n
  int* rev_start;        // n + 1
  int* rev_slot;
  int max_nei;
  int capacity;          // slots allocated
};

struct OldList {
  const int* s_jgi;
  const int* l_n;
  const Vec3f* spring;
};

// Host-visible run status, written by the check and build functors.
struct StepStatus {
  int rebuild;          // 1: some particle may soon leave its skin
  int error;            // 0 none, 1 non-finite state, 2 speed above the blow-up limit, 3 list overflow,
                        // 4 more list slots needed than allocated
  int error_particle;   // first offending particle, -1 none
  int max_count;        // largest per-particle neighbour count seen at the last build
  int list_total;       // slots used by the last build
};

template <class F>
constexpr void check_functor() {
  static_assert(std::is_trivially_copyable_v<F>, "functors must hold raw views only");
}

// Half kick of velocity Verlet, v += dt/2 F/m and w += dt/2 T/I (h_m = dt/2m, h_i = dt/2I),
// under the particle's constraints: fixed (not integrated), vertical velocity held, or a
// driven horizontal velocity.
ICEDEM_HD ICEDEM_INLINE void half_kick(unsigned char fl, Vec3& v, Vec3& w, Vec3 f, Vec3 t, double h_m, double h_i,
                                       Vec3 drive) {
  if (!(fl & 1)) {
    const double vz = v.z;
    v += h_m * f;
    w += h_i * t;
    if (fl & 4) v.z = vz;  // vertical velocity prescribed (test supports and pins)
  }
  if (fl & 2) {
    v.x = drive.x;
    v.y = drive.y;
  }
}

// Velocity Verlet around the force pass: the second half kick of the previous step (when
// one is pending, i.e. after every force pass but the set-up one), the first half kick of
// this step, and the drift x += dt v. The second half kick is taken here rather than at the
// end of the force pass because other particles read this particle's velocity there.
struct KickDrift {
  ParticleView p;
  Vec3 drive;
  double dt, h_m, h_i;
  int pending;
  ICEDEM_HD void operator()(int i) const {
    const unsigned char fl = p.flags[i];
    Vec3 v = p.v[i], w = p.w[i];
    const Vec3 f = p.f[i], t = p.t[i];
    if (pending) half_kick(fl, v, w, f, t, h_m, h_i, drive);
    half_kick(fl, v, w, f, t, h_m, h_i, drive);
    p.v[i] = v;
    p.w[i] = w;
    p.x[i] += dt * v;
    p.q[i] = physics::integrate_orientation(p.q[i], w, dt);
  }
};

// Contact of one particle with the leg members in its bucket (paper Figs. 4-5): spring-
// dashpot normal force, viscously regularised Coulomb friction. On record steps it also
// writes each leg's share, the load on the leg being minus the force on the ice.
ICEDEM_HD ICEDEM_INLINE void structure_force(const StructureView& s, const physics::StructureParams& sp,
                                             double radius, int i, int n, const Kin& a, Vec3& ft, Vec3& tt) {
  // Each leg's share goes straight into this particle's entries of `loads` (no other
  // thread touches them), zeroed first on record steps.
  if (s.record)
    for (int c = 0; c < 6 * s.n_legs; ++c) s.loads[static_cast<long long>(c) * n + i] = 0.f;
  const Vec3 x = a.x;
  const double gx = (x.x - s.grid.origin.x) / s.grid.cell, gy = (x.y - s.grid.origin.y) / s.grid.cell,
               gz = (x.z - s.grid.origin.z) / s.grid.cell;
  if (!(gx >= 0 && gy >= 0 && gz >= 0 && gx < s.grid.nx && gy < s.grid.ny && gz < s.grid.nz)) return;
  const unsigned b = physics::cell_index(s.grid, static_cast<int>(gx), static_cast<int>(gy), static_cast<int>(gz));
  for (int k = s.bucket_start[b]; k < s.bucket_start[b + 1]; ++k) {
    const physics::Member m = s.members[s.bucket_members[k]];
    const physics::MemberHit h = physics::member_contact(m, s.leg_offset[m.leg], x, radius);
    if (h.mode == physics::kNoContact) continue;
    const Vec3 nrm = h.normal;
    const Vec3 rc = (-radius) * nrm;
    const Vec3 vrel = (a.v + cross(a.w, rc)) - s.leg_velocity[m.leg];
    const double vn = dot(vrel, nrm);
    double fn = sp.kn * h.overlap - sp.damp_n * vn;
    fn = fn > 0.0 ? fn : 0.0;  // a wall does not pull
    const Vec3 vt = vrel - vn * nrm;
    const double vtn = physics::norm(vt);
    Vec3 f = fn * nrm;
    if (vtn > 0.0) {
      const double cap = sp.friction * fn, visc = sp.damp_t * vtn;
      f -= ((cap < visc ? cap : visc) / vtn) * vt;
    }
    ft += f;
    tt += cross(rc, f - fn * nrm);
    if (s.record) {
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

// Per-leg state: rigid (fixed) or a one-degree-of-freedom mass-spring-damper along `dir`.
struct LegDynamics {
  double mass, stiffness, damping;
  Vec3 dir;
  int compliant;
};

// One thread: store the summed leg loads as a sample and advance compliant legs
// (semi-implicit Euler, m u'' + c u' + k u = F . dir).
struct LegUpdate {
  const double* sums;  // n_legs * 6
  double* samples;     // [slot][leg][9]: F, M, offset
  Vec3* leg_offset;
  Vec3* leg_velocity;
  const LegDynamics* dyn;
  int n_legs, slot, store;
  double dt;
  ICEDEM_HD void operator()(int) const {
    for (int l = 0; l < n_legs; ++l) {
      const double* F = sums + 6 * l;
      if (dyn[l].compliant) {
        const Vec3 d = dyn[l].dir;
        const double u = dot(leg_offset[l], d), ud = dot(leg_velocity[l], d);
        const double fd = F[0] * d.x + F[1] * d.y + F[2] * d.z;
        const double a = (fd - dyn[l].damping * ud - dyn[l].stiffness * u) / dyn[l].mass;
        const double ud1 = ud + dt * a;
        leg_velocity[l] = ud1 * d;
        leg_offset[l] = (u + dt * ud1) * d;
      }
      if (store) {
        double* o = samples + (static_cast<long long>(slot) * n_legs + l) * 9;
        for (int c = 0; c < 6; ++c) o[c] = F[c];
        o[6] = leg_offset[l].x;
        o[7] = leg_offset[l].y;
        o[8] = leg_offset[l].z;
      }
    }
  }
};

// What each part of ParticleStep computes; all on in a run, masked only by the profiler.
enum StepPart : int { kPartBonds = 1, kPartContacts = 2, kPartStructure = 4, kPartAll = 7 };


// The forces on one particle after the drift, in a single pass: the bonds it owns (eq. 1;
// a broken bond goes on as a frictional contact), its unbonded contacts, the legs, water,
// edge springs, gravity and damping. A bond's other particle adds its share in BondGather. An unbonded contact is computed by
// both its particles with the same arguments in the same order (i < j), so the two forces
// are exact negatives; the lower particle writes the pair's new history. Sums are taken in
// a fixed order, so the result does not depend on the thread schedule.
struct ParticleStep {
  ParticleView p;
  BondView b;
  NeighborView nb;
  StructureView s;
  physics::BondParams bp;
  physics::ContactParams cp;
  physics::StructureParams sp;
  physics::WaterParams water;
  Vec3 gravity;
  double mass, inertia, radius, damp_lin, damp_rot, edge_k, edge_c, dt;
  int parts;
  ICEDEM_HD void operator()(int i) const {
    const Kin self{p.x[i], p.v[i], p.w[i]};
    Vec3 f{0, 0, 0}, t{0, 0, 0};
    if (parts & kPartBonds) {
      for (int k = b.own_start[i]; k < b.own_start[i + 1]; ++k) {
        const int j = b.bj[k];
        const Kin other{p.x[j], p.v[j], p.w[j]};
        BondState st = b.load(k);
        BondForce out{};
        if (st.status != physics::kBondBroken) {
          out = physics::bond_update(bp, b.rest[k], st, self, other, dt);
          if (st.status == physics::kBondBroken) st.shear = Vec3f{0.f, 0.f, 0.f};  // the contact starts unloaded
        }
        if (st.status == physics::kBondBroken) out = physics::contact_update(cp, radius, st.shear, self, other, dt);
        b.store(k, st);
        b.store_partner(k, PartnerLoad{Vec3f{-out.force_i.x, -out.force_i.y, -out.force_i.z}, out.torque_j});
        f += to_d(out.force_i);
        t += to_d(out.torque_i);
      }
    }
    if (parts & kPartContacts) {
      for (int k = nb.s_jgi[i]; k < nb.s_jgi[i + 1]; ++k) {
        const int j = nb.l_n[k];
        Vec3f h = nb.spring[k];
        const BondForce out = physics::contact_update(cp, radius, h, self, Kin{p.x[j], p.v[j], p.w[j]}, dt);
        nb.spring_next[k] = h;
        f += to_d(out.force_i);
        t += to_d(out.torque_i);
      }
      for (int r = nb.rev_start[i]; r < nb.rev_start[i + 1]; ++r) {
        const int k = nb.rev_slot[r];
        const int j = nb.l_p[k];
        Vec3f h = nb.spring[k];
        const BondForce out = physics::contact_update(cp, radius, h, Kin{p.x[j], p.v[j], p.w[j]}, self, dt);
        f -= to_d(out.force_i);
        t += to_d(out.torque_j);
      }
    }
    if ((parts & kPartStructure) && s.n_members > 0) structure_force(s, sp, radius, i, p.n, self, f, t);
    const physics::WaterForce wf =
        physics::water_force(water, radius, mass, inertia, self.x, self.v, self.w, p.slab_lo[i], p.slab_hi[i]);
    f += wf.force;
    t += wf.torque;
    const Vec3 en = to_d(p.edge_normal[i]);
    if (en.x != 0.0 || en.y != 0.0 || en.z != 0.0) {
      // Far-field ice: a spring and dashpot normal to the sheet's lateral edge.
      const double u = dot(self.x - p.anchor[i], en), un = dot(self.v, en);
      f -= (edge_k * u + edge_c * un) * en;
    }
    f += mass * gravity + p.f_ext[i] - (mass * damp_lin) * self.v;
    t -= (inertia * damp_rot) * self.w;
    p.f[i] = f;
    p.t[i] = t;
  }
};

// After ParticleStep: each particle adds the shares of the bonds it does not own.
struct BondGather {
  ParticleView p;
  BondView b;
  ICEDEM_HD void operator()(int i) const {
    const int s = b.in_start[i], e = b.in_start[i + 1];
    if (s == e) return;
    Vec3 f = p.f[i], t = p.t[i];
    for (int r = s; r < e; ++r) {
      const PartnerLoad l = b.load_partner(b.in_bond[r]);
      f += to_d(l.force);
      t += to_d(l.torque);
    }
    p.f[i] = f;
    p.t[i] = t;
  }
};

// True when particles i < j share a bond (searched in the bonds i owns, at most 12).
ICEDEM_HD ICEDEM_INLINE bool bonded(const BondView& b, int i, int j) {
  for (int k = b.own_start[i]; k < b.own_start[i + 1]; ++k)
    if (b.bj[k] == j) return true;
  return false;
}

// Paper step 1: cell index of every particle, ids to be sorted with it.
struct CellKeys {
  const Vec3* x;
  NeighborView nb;
  physics::GridParams g;
  ICEDEM_HD void operator()(int i) const {
    int cx, cy, cz;
    physics::cell_coords(g, x[i], cx, cy, cz);
    nb.cell_key[i] = physics::cell_index(g, cx, cy, cz);
    nb.sorted_id[i] = i;
  }
};

// Fig. 7(b): first and one-past-last sorted position of each occupied cell.
struct CellRanges {
  const unsigned* sorted_key;
  NeighborView nb;
  int n;
  ICEDEM_HD void operator()(int k) const {
    const unsigned c = sorted_key[k];
    if (k == 0 || sorted_key[k - 1] != c) nb.cell_start[c] = k;
    if (k == n - 1 || sorted_key[k + 1] != c) nb.cell_end[c] = k + 1;
  }
};

// Visits the j > i within the cut-off of particle i that share no bond with it, in the
// order of the 27-cell search (paper step 2): cells z, y, x, then sorted position.
template <class Visit>
ICEDEM_HD ICEDEM_INLINE void for_each_candidate(const Vec3* x, const NeighborView& nb, const BondView& b,
                                                const physics::GridParams& g, double cutoff2, int i,
                                                Visit&& visit) {
  int cx, cy, cz;
  physics::cell_coords(g, x[i], cx, cy, cz);
  for (int dz = -1; dz <= 1; ++dz) {
    const int z = cz + dz;
    if (z < 0 || z >= g.nz) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= g.ny) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = cx + dx;
        if (xx < 0 || xx >= g.nx) continue;
        const unsigned c = physics::cell_index(g, xx, y, z);
        const int s = nb.cell_start[c];
        if (s < 0) continue;
        const int e = nb.cell_end[c];
        for (int k = s; k < e; ++k) {
          const int j = nb.sorted_id[k];
          if (j <= i) continue;
          if (physics::norm2(x[j] - x[i]) >= cutoff2) continue;
          if (bonded(b, i, j)) continue;
          visit(j);
        }
      }
    }
  }
}

// Paper step 2: the count n_jgi[i] of neighbours j > i.
struct CountNeighbors {
  const Vec3* x;
  NeighborView nb;
  BondView b;
  physics::GridParams g;
  double cutoff2;
  StepStatus* status;
  ICEDEM_HD void operator()(int i) const {
    int count = 0;
    for_each_candidate(x, nb, b, g, cutoff2, i, [&count](int) { ++count; });
    if (count > nb.max_nei) {
      physics::atomic_max(&status->max_count, count);
      physics::atomic_cas(&status->error_particle, -1, i);
      status->error = 3;
      count = nb.max_nei;
    }
    nb.n_jgi[i] = count;
  }
};

// After the prefix sum: the slots the build needs, checked against those allocated.
struct ListGuard {
  const int* s_jgi;
  StepStatus* status;
  int n, capacity;
  ICEDEM_HD void operator()(int) const {
    const int total = s_jgi[n];
    status->list_total = total;
    if (total > capacity) status->error = 4;
  }
};

// Paper Table 1 with eq. (3): I_list = s_jgi[i-1] + I_nei; L_p = i, L_n = j. The search is
// repeated rather than kept in an A_nei table, so that no n x max_nei array is held. The
// tangential history is carried over from the previous list, and the slots where each
// particle is L_n are counted (for the reverse rows).
struct FillList {
  const Vec3* x;
  NeighborView nb;
  BondView b;
  OldList old;
  physics::GridParams g;
  double cutoff2;
  ICEDEM_HD void operator()(int i) const {
    const int base = nb.s_jgi[i];
    const int cnt = nb.n_jgi[i];
    int m = 0;
    for_each_candidate(x, nb, b, g, cutoff2, i, [&](int j) {
      const int slot = base + m;
      if (m >= cnt || slot >= nb.capacity) return;
      ++m;
      nb.l_p[slot] = i;
      nb.l_n[slot] = j;
      Vec3f h{0.f, 0.f, 0.f};
      for (int k = old.s_jgi[i]; k < old.s_jgi[i + 1]; ++k)
        if (old.l_n[k] == j) h = old.spring[k];
      nb.spring_next[slot] = h;
      physics::atomic_add(&nb.rev_count[j], 1);
    });
  }
};

// Places each slot in its L_n particle's reverse row, then sorts the row by slot so that
// the gather order does not depend on thread timing.
struct FillReverse {
  NeighborView nb;
  int* cursor;
  ICEDEM_HD void operator()(int i) const {
    for (int k = nb.s_jgi[i]; k < nb.s_jgi[i + 1]; ++k) {
      const int j = nb.l_n[k];
      const int pos = nb.rev_start[j] + physics::atomic_add(&cursor[j], 1);
      nb.rev_slot[pos] = k;
    }
  }
};

struct SortReverseRows {
  NeighborView nb;
  ICEDEM_HD void operator()(int j) const {
    const int s = nb.rev_start[j], e = nb.rev_start[j + 1];
    for (int a = s + 1; a < e; ++a) {
      const int v = nb.rev_slot[a];
      int c = a - 1;
      while (c >= s && nb.rev_slot[c] > v) {
        nb.rev_slot[c + 1] = nb.rev_slot[c];
        --c;
      }
      nb.rev_slot[c + 1] = v;
    }
  }
};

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

// Render data (see RenderPack): particles and bonds in one launch over max(n, bonds).
struct PackRender {
  ParticleView p;
  BondView b;
  float* pos_radius;
  float* key;
  float* bond_state;
  const int* floe;  // mode 1
  Vec3 origin;
  double radius, soft_ratio, level;
  int mode;
  float frame;
  ICEDEM_HD static float damage(const BondState& s, double ratio) {
    if (s.status == physics::kBondBroken) return 1.f;
    const double r = s.rn_max > s.rs_max ? s.rn_max : s.rs_max;
    const double d = (r - 1.0) / (ratio - 1.0);
    return static_cast<float>(d < 0.0 ? 0.0 : (d > 1.0 ? 1.0 : d));
  }
  ICEDEM_HD void operator()(int k) const {
    if (k < p.n) {
      const Vec3 x = p.x[k] - origin;
      pos_radius[4 * k] = static_cast<float>(x.x);
      pos_radius[4 * k + 1] = static_cast<float>(x.y);
      pos_radius[4 * k + 2] = static_cast<float>(x.z);
      pos_radius[4 * k + 3] = static_cast<float>(radius);
      float v = 0.f;
      if (mode == 0) {
        for_each_bond(b, k, [&](int bond, int) { v = fmaxf(v, damage(b.load(bond), soft_ratio)); });
      } else if (mode == 1) {
        v = static_cast<float>(floe[k]);
      } else if (mode == 2) {
        v = static_cast<float>(physics::norm(p.v[k]));
      } else if (mode == 3) {
        v = static_cast<float>(level - p.x[k].z);
      }
      key[k] = v;
    }
    if (k < b.n) {
      const BondState s = b.load(k);
      const float old = bond_state[k];
      if (s.status == physics::kBondBroken)
        bond_state[k] = old >= 2.f ? old : 2.f + frame;  // remember the frame it broke
      else
        bond_state[k] = damage(s, soft_ratio) + (s.status == physics::kBondSoftening ? 1.f : 0.f);
    }
  }
};

// Jamming between legs (see JamStats): the plan-view zone between the legs, a convex
// polygon (counter-clockwise), and how close to a member counts as touching it.
struct JamZone {
  double x[kMaxLegs], y[kMaxLegs];
  int vertices;      // 0: no zone
  double reach;      // a particle touches a member within this gap, m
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
    const double gx = (x.x - s.grid.origin.x) / s.grid.cell, gy = (x.y - s.grid.origin.y) / s.grid.cell,
                 gz = (x.z - s.grid.origin.z) / s.grid.cell;
    if (!(gx >= 0 && gy >= 0 && gz >= 0 && gx < s.grid.nx && gy < s.grid.ny && gz < s.grid.nz)) return;
    const unsigned c = physics::cell_index(s.grid, static_cast<int>(gx), static_cast<int>(gy), static_cast<int>(gz));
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

struct ResetStatus {
  StepStatus* status;
  ICEDEM_HD void operator()(int) const { *status = StepStatus{0, 0, -1, 0, status->list_total}; }
};

struct StoreReference {
  ParticleView p;
  ICEDEM_HD void operator()(int i) const { p.x_ref[i] = to_f(p.x[i]); }
};

// Status check every few steps: a particle whose displacement since the last build, plus
// the distance it may cover before the host acts on this check, exceeds skin/2 asks for a
// rebuild; non-finite or runaway particles stop the run.
struct CheckStatus {
  ParticleView p;
  StepStatus* status;
  double half_skin, lookahead_time, vmax;
  ICEDEM_HD void operator()(int i) const {
    const Vec3 x = p.x[i], v = p.v[i];
    const double s = x.x + x.y + x.z + v.x + v.y + v.z + p.w[i].x + p.w[i].y + p.w[i].z;
    if (!(s == s) || s - s != 0.0) {
      if (physics::atomic_cas(&status->error_particle, -1, i) == -1) status->error = 1;
      return;
    }
    const double speed = physics::norm(v);
    if (speed > vmax) {
      if (physics::atomic_cas(&status->error_particle, -1, i) == -1) status->error = 2;
      return;
    }
    const double disp = physics::norm(x - to_d(p.x_ref[i])) + speed * lookahead_time;
    if (disp > half_skin) physics::atomic_max(&status->rebuild, 1);
  }
};

}  // namespace icedem::kernels
