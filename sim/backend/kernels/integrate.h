#pragma once
// Kernels of the integration: velocity Verlet around the force pass, the fused force pass of
// a particle (its bonds, contacts, legs, water, edge springs, body forces), and the gather
// of the bond shares computed by their owners.
#include "sim/backend/kernels/structure.h"
#include "sim/backend/kernels/views.h"
#include "sim/physics/body_forces.h"
#include "sim/physics/bond_law.h"
#include "sim/physics/contact_law.h"
#include "sim/physics/integrator.h"
#include "sim/physics/water.h"

namespace icedem::kernels {

// The second half kick of the previous step (when one is pending, i.e. after every force
// pass but the set-up one), the first half kick of this step, and the drift. The second half
// kick is taken here rather than at the end of the force pass because other particles read
// this particle's velocity there.
struct KickDrift {
  ParticleView p;
  Vec3 drive;
  double dt, h_m, h_i;
  float crush_max;  // kMaxCrush R, m
  int pending;
  ICEDEM_HD void operator()(int i) const {
    const unsigned char fl = p.flags[i];
    Vec3 v = p.v[i], w = p.w[i];
    const Vec3 f = p.force[i], t = p.torque[i];
    if (pending) physics::half_kick(fl, v, w, f, t, h_m, h_i, drive);
    physics::half_kick(fl, v, w, f, t, h_m, h_i, drive);
    p.v[i] = v;
    p.w[i] = w;
    physics::drift(p.x[i], p.q[i], v, w, dt);
    // The crushing the last force pass asked for (docs/model.md, "Crushing"), up to kMaxCrush R.
    const float grow = p.crush_step[i];
    if (grow > 0.f) {
      const float c = p.crush[i] + grow;
      p.crush[i] = c < crush_max ? c : crush_max;
      p.crush_step[i] = 0.f;
    }
  }
};

// A CPU thread's scratch for ParticleStep::block: for each bond of the block the law's
// forces and new history as if it held, and the bond's outcome.
struct BondBlockScratch {
  BondForce* law;
  float* next;       // kBondStateFloats x capacity
  int* next_status;  // capacity
  BondForce* out;
  int capacity;
};

// What each part of ParticleStep computes; all on in a run, masked only by the profiler.
enum StepPart : int { kPartBonds = 1, kPartContacts = 2, kPartStructure = 4, kPartAll = 7 };

// The forces on one particle after the drift, in a single pass: the bonds it owns (eq. 1; a
// broken bond goes on as a frictional contact), its unbonded contacts, the legs, water, edge
// springs, gravity and damping. A bond's other particle adds its share in BondGather. An
// unbonded contact is computed by both its particles with the same arguments in the same
// order (i < j), so the two forces are exact negatives; the lower particle writes the pair's
// new history. Sums are taken in a fixed order, so the result does not depend on the thread
// schedule.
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
  double mass, inertia, radius, damp_lin, damp_rot, edge_k, edge_zeta;
  Vec3 anchor_shift, anchor_velocity;  // the far-field ice's drift since the start, and its velocity
  double dt;
  int parts;
  float pulverised_at;  // physics::pulverised_depth(radius): a particle crushed this deep is dust

  // The pair's crushed depths, summed in the pair's order (i < j) so both particles get the
  // same sum and so the same force.
  ICEDEM_HD float crushed(int lo, int hi) const { return p.crush[lo] + p.crush[hi]; }
  ICEDEM_HD bool dust(int k) const { return p.crush[k] >= pulverised_at; }  // physics::pulverised
  ICEDEM_HD Kin kin(int i) const { return Kin{p.x[i], p.v[i], p.w[i]}; }
  // Bond k of owner i (other particle j) this step. `law(next)` runs the bond law of a bond
  // that holds (physics::bond_law_holding), leaving its new history in `next`; it is asked
  // only for such a bond. A pulverised end breaks the bond; a bond that breaks goes on as a
  // frictional contact that starts unloaded, and acts as one from the step it breaks.
  template <class Law>
  ICEDEM_HD ICEDEM_INLINE BondForce bond_step(int i, int j, const Kin& self, const Kin& other, BondState& st,
                                              const Law& law) const {
    const bool gone = dust(i) || dust(j);
    BondForce out{{0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, 0.f};
    if (gone && st.status != physics::kBondBroken) {  // pulverised ice holds nothing together
      st.status = physics::kBondBroken;
      st.shear = Vec3f{0.f, 0.f, 0.f};
    }
    if (st.status != physics::kBondBroken) {
      BondState next;
      out = law(next);
      st = next;
      if (st.status == physics::kBondBroken) st.shear = Vec3f{0.f, 0.f, 0.f};  // the contact starts unloaded
    }
    if (st.status == physics::kBondBroken && !gone)
      out = physics::contact_update(cp, radius, st.shear, self, other, dt, crushed(i, j));
    return out;
  }
  ICEDEM_HD ICEDEM_INLINE BondForce bond_law(int k, int i, int j, const Kin& self, const Kin& other,
                                             const BondState& st, BondState& next) const {
    return physics::bond_law_holding(bp, b.rest[k], st, next, self, other, dt, crushed(i, j));
  }
  ICEDEM_HD static PartnerLoad partner_share(const BondForce& out) {
    return PartnerLoad{Vec3f{-out.force_i.x, -out.force_i.y, -out.force_i.z}, out.torque_j, out.crush};
  }
  ICEDEM_HD static void add_own_share(const BondForce& out, Vec3& f, Vec3& t, float& grow) {
    f += to_d(out.force_i);
    t += to_d(out.torque_i);
    grow = out.crush > grow ? out.crush : grow;
  }
  ICEDEM_HD void bonds(int i, const Kin& self, Vec3& f, Vec3& t, float& grow) const {
    for (int k = b.own_start[i]; k < b.own_start[i + 1]; ++k) {
      const int j = b.bj[k];
      const Kin other = kin(j);
      BondState st = b.load(k);
      const BondState held = st;
      const BondForce out =
          bond_step(i, j, self, other, st, [&](BondState& next) { return bond_law(k, i, j, self, other, held, next); });
      b.store(k, st);
      b.store_partner(k, partner_share(out));
      add_own_share(out, f, t, grow);
    }
  }
  ICEDEM_HD void contacts(int i, const Kin& self, Vec3& f, Vec3& t, float& grow) const {
    for (int k = nb.s_jgi[i]; k < nb.s_jgi[i + 1]; ++k) {
      const int j = nb.l_n[k];
      Vec3f h = nb.spring[k];
      if (dust(i) || dust(j)) {
        nb.spring_next[k] = Vec3f{0.f, 0.f, 0.f};
        continue;
      }
      const BondForce out =
          physics::contact_update(cp, radius, h, self, Kin{p.x[j], p.v[j], p.w[j]}, dt, crushed(i, j));
      nb.spring_next[k] = h;
      f += to_d(out.force_i);
      t += to_d(out.torque_i);
      grow = out.crush > grow ? out.crush : grow;
    }
    for (int r = nb.rev_start[i]; r < nb.rev_start[i + 1]; ++r) {
      const int k = nb.rev_slot[r];
      const int j = nb.l_p[k];
      if (dust(i) || dust(j)) continue;
      Vec3f h = nb.spring[k];
      const BondForce out =
          physics::contact_update(cp, radius, h, Kin{p.x[j], p.v[j], p.w[j]}, self, dt, crushed(j, i));
      f -= to_d(out.force_i);
      t += to_d(out.torque_j);
      grow = out.crush > grow ? out.crush : grow;
    }
  }
  // Everything but the bonds, after them (in this order, so that the sums do not depend on
  // how the bonds were computed).
  ICEDEM_HD void after_bonds(int i, const Kin& self, Vec3 f, Vec3 t, float grow) const {
    if (parts & kPartContacts) contacts(i, self, f, t, grow);
    if ((parts & kPartStructure) && s.n_members > 0) structure_force(s, sp, radius, self, p.crush[i], grow, f, t);
    if (grow > 0.f) p.crush_step[i] = grow;  // zero otherwise since the kick (KickDrift)
    const physics::WaterForce wf =
        physics::water_force(water, radius, mass, inertia, self.x, self.v, self.w, p.slab_lo[i], p.slab_hi[i]);
    f += wf.force;
    t += wf.torque;
    const Vec3 en = to_d(p.edge_normal[i]);
    if (physics::has_edge_spring(en))
      f += physics::edge_spring_force(self.x, self.v - anchor_velocity, p.anchor[i] + anchor_shift, en, edge_k,
                                      edge_zeta, mass);
    f += physics::body_force(mass, gravity, p.f_ext[i], damp_lin, self.v);
    t -= physics::rotational_damping(inertia, damp_rot, self.w);
    p.force[i] = f;
    p.torque[i] = t;
  }
  // The GPU's form of the pass: one thread a particle, its own bonds one after another.
  ICEDEM_HD void operator()(int i) const {
    const Kin self = kin(i);
    Vec3 f{0, 0, 0}, t{0, 0, 0};
    float grow = 0.f;  // the crushing this step asks of the particle (the largest of its contacts')
    if (parts & kPartBonds) bonds(i, self, f, t, grow);
    after_bonds(i, self, f, t, grow);
  }

  // The CPU's form (cpu::Exec::for_each_block): the particles [i0, i1) together. First the
  // bond law over all the bonds they own in one loop without branches, which the compiler
  // turns into vector code; then, one by one, the bonds acting as contacts; then each
  // particle's sums, in the order of operator(). `out` holds a BondForce for each of the
  // block's bonds. The same functions compute the same bonds as operator(), so both forms
  // give the same bits.
  int bonds_of(int i0, int i1) const { return (parts & kPartBonds) ? b.own_start[i1] - b.own_start[i0] : 0; }
  void block(int i0, int i1, BondBlockScratch& w) const {
    BondForce* __restrict out = w.out;
    if (parts & kPartBonds) {
      const int k0 = b.own_start[i0], k1 = b.own_start[i1];
      // The law for every bond as if it held, into the scratch. A copy of the views that the
      // stores below cannot reach (they could alias *this), so that they stay in registers.
      {
        const ParticleStep step = *this;
        BondForce* __restrict law = w.law;
        float* __restrict next = w.next;
        int* __restrict next_status = w.next_status;
        const int cap = w.capacity;
        // The loop writes only bond k's scratch, and reads particles and bonds it never writes.
#if !defined(__CUDACC__)
#pragma GCC ivdep
#endif
        for (int k = k0; k < k1; ++k) {
          const int i = step.b.bi[k], j = step.b.bj[k];
          BondState st = step.b.load(k);
          BondState nx;
          law[k - k0] = step.bond_law(k, i, j, step.kin(i), step.kin(j), st, nx);
          int c = 0;
#define ICEDEM_KEEP_FLOAT(member) next[(c++) * cap + (k - k0)] = nx.member;
          ICEDEM_BOND_STATE_FLOATS(ICEDEM_KEEP_FLOAT)
#undef ICEDEM_KEEP_FLOAT
          next_status[k - k0] = nx.status;
        }
      }
      // Then each bond's outcome, in bond order, from the law's result where it holds.
      for (int k = k0; k < k1; ++k) {
        const int i = b.bi[k], j = b.bj[k];
        BondState st = b.load(k);
        const int q = k - k0;
        out[q] = bond_step(i, j, kin(i), kin(j), st, [&](BondState& nx) {
          int c = 0;
#define ICEDEM_TAKE_FLOAT(member) nx.member = w.next[(c++) * w.capacity + q];
          ICEDEM_BOND_STATE_FLOATS(ICEDEM_TAKE_FLOAT)
#undef ICEDEM_TAKE_FLOAT
          nx.status = static_cast<unsigned char>(w.next_status[q]);
          return w.law[q];
        });
        b.store(k, st);
        b.store_partner(k, partner_share(out[q]));
      }
    }
    for (int i = i0; i < i1; ++i) {
      Vec3 f{0, 0, 0}, t{0, 0, 0};
      float grow = 0.f;
      if (parts & kPartBonds)
        for (int k = b.own_start[i]; k < b.own_start[i + 1]; ++k) add_own_share(out[k - b.own_start[i0]], f, t, grow);
      after_bonds(i, kin(i), f, t, grow);
    }
  }
};

// After ParticleStep: each particle adds the shares of the bonds it does not own.
struct BondGather {
  ParticleView p;
  BondView b;
  ICEDEM_HD void operator()(int i) const {
    const int s = b.in_start[i], e = b.in_start[i + 1];
    if (s == e) return;
    Vec3 f = p.force[i], t = p.torque[i];
    const float own = p.crush_step[i];
    float grow = own;
    for (int r = s; r < e; ++r) {
      const PartnerLoad l = b.load_partner(b.in_bond[r]);
      f += to_d(l.force);
      t += to_d(l.torque);
      grow = l.crush > grow ? l.crush : grow;
    }
    p.force[i] = f;
    p.torque[i] = t;
    if (grow > own) p.crush_step[i] = grow;
  }
};

}  // namespace icedem::kernels
