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

// A particle's crushed depth after the crushing a force pass asked for (docs/model.md,
// "Crushing"), up to kMaxCrush R: KickDrift's and the fused kick's, one arithmetic.
ICEDEM_HD ICEDEM_INLINE float crushed_after(float crush, float grow, float crush_max) {
  const float c = crush + grow;
  return c < crush_max ? c : crush_max;
}

// The shares of the bonds a particle does not own, computed by their owners in the force
// pass, added to its force, torque and crushing in its incoming-bond order.
ICEDEM_HD ICEDEM_INLINE void add_partner_share(const PartnerLoad& l, Vec3& f, Vec3& t, float& grow) {
  f += to_d(l.force);
  t += to_d(l.torque);
  grow = l.crush > grow ? l.crush : grow;
}
ICEDEM_HD ICEDEM_INLINE void gather_bond_shares(const BondView& b, int i, Vec3& f, Vec3& t, float& grow) {
  for (int r = b.in_start[i]; r < b.in_start[i + 1]; ++r) add_partner_share(b.load_partner(b.in_bond[r]), f, t, grow);
}

// The gather of the last force pass's bond shares (when one is pending: `gather`), the second
// half kick of the previous step (when one is pending, i.e. after every force pass but the
// set-up one), the first half kick of this step, and the drift. The second half kick is
// taken here rather than at the end of the force pass because other particles read this
// particle's velocity there; the gather is taken here so that the step has no launch of its
// own for it and the forces are read once (BondGather does it alone where the host needs the
// forces: a download or a snapshot). The legs' step of the last force pass (LegStep: their
// loads into the load interval, compliant legs advanced) rides along on the first thread:
// nothing else in the kick reads the legs, and the next force pass comes after it.
struct KickDrift {
  ParticleView p;
  BondView b;
  Vec3 drive;
  double dt, h_m, h_i;
  float crush_max;  // kMaxCrush R, m
  int pending;
  int gather;
  PendingLegStep leg;  // the last force pass's LegStep, run by the first thread (no launch of its own)
  ICEDEM_HD void operator()(int i) const {
    if (leg.run && i == 0) leg.leg(0);
    const unsigned char fl = p.flags[i];
    Vec3 v = p.v[i], w = p.w[i];
    Vec3 f = p.force[i], t = p.torque[i];
    float grow = p.crush_step[i];
    if (gather) gather_bond_shares(b, i, f, t, grow);
    if (pending) physics::half_kick(fl, v, w, f, t, h_m, h_i, drive);
    physics::half_kick(fl, v, w, f, t, h_m, h_i, drive);
    p.v[i] = v;
    p.w[i] = w;
    physics::drift(p.x[i], v, dt);
    // The crushing the last force pass asked for (docs/model.md, "Crushing"), up to kMaxCrush R.
    if (grow > 0.f) {
      p.crush[i] = crushed_after(p.crush[i], grow, crush_max);
      p.crush_step[i] = 0.f;
    }
  }
};

// A CPU thread's scratch for ParticleStep::block, row by row (field c of the block's bond q
// at [c * capacity + q], as BondView).
struct BondBlockScratch {
  static constexpr int kForceFloats = 10;  // force_i, torque_i, torque_j, crush
  // capacity: the bond held at the start of the step; then, that the vector loop settled it
  int* held;
  float* out;  // kForceFloats x capacity: the bond's forces
  int capacity;

  ICEDEM_HD ICEDEM_INLINE static void put(float* rows, int cap, int q, const BondForce& f) {
    rows[q] = f.force_i.x;
    rows[cap + q] = f.force_i.y;
    rows[2 * cap + q] = f.force_i.z;
    rows[3 * cap + q] = f.torque_i.x;
    rows[4 * cap + q] = f.torque_i.y;
    rows[5 * cap + q] = f.torque_i.z;
    rows[6 * cap + q] = f.torque_j.x;
    rows[7 * cap + q] = f.torque_j.y;
    rows[8 * cap + q] = f.torque_j.z;
    rows[9 * cap + q] = f.crush;
  }
  ICEDEM_HD ICEDEM_INLINE static BondForce get(const float* rows, int cap, int q) {
    return BondForce{Vec3f{rows[q], rows[cap + q], rows[2 * cap + q]},
                     Vec3f{rows[3 * cap + q], rows[4 * cap + q], rows[5 * cap + q]},
                     Vec3f{rows[6 * cap + q], rows[7 * cap + q], rows[8 * cap + q]}, rows[9 * cap + q]};
  }
};

// The kick and drift that the force pass takes for the next step when the kick is fused
// (the same values KickDrift would take: h = dt / 2 over the mass and the inertia, the drive
// now, kMaxCrush R).
struct FusedKick {
  int on;
  double h_m, h_i;
  Vec3 drive;
  float crush_max;
};

// What each part of ParticleStep computes; all on in a run, masked only by the profiler.
enum StepPart : int { kPartBonds = 1, kPartContacts = 2, kPartStructure = 4, kPartAll = 7 };

// The forces on one particle after the drift, in a single pass: the bonds it owns (eq. 1; a
// broken bond goes on as a frictional contact), its unbonded contacts, the legs, water, edge
// springs, gravity and damping. A bond's other particle adds its share in the next kick
// (gathered shares) or computes the bond itself at the end of its pass (recomputed). An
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
  FusedKick kick;       // on: the next step's kick and drift taken here (physics::SimParams::fused_kick)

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
    return physics::bond_law_holding(bp, b.rest[k], st, next, self, other, dt, crushed(i, j), b.strength[k]);
  }
  ICEDEM_HD static PartnerLoad partner_share(const BondForce& out) {
    return PartnerLoad{Vec3f{-out.force_i.x, -out.force_i.y, -out.force_i.z}, out.torque_j, out.crush};
  }
  // Bond k between i < j this step from its state `st` (left with the new state): the one
  // evaluation both of its particles make.
  ICEDEM_HD ICEDEM_INLINE BondForce evaluate(int k, int i, int j, const Kin& lo, const Kin& hi, BondState& st) const {
    const BondState held = st;
    return bond_step(i, j, lo, hi, st, [&](BondState& next) { return bond_law(k, i, j, lo, hi, held, next); });
  }
  // The terms of a particle's sums, item by item, each as the share it adds (add_partner_share):
  // the owner's bond k (its new state and, gathered, the other particle's share stored), the
  // unbonded contact of list slot k where i is the lower particle (the new history stored) and
  // where it is the higher one, and (recomputed shares) bond k where i is the higher particle.
  // A pulverised pair's contact adds zero. The GPU's forms (operator() here, cuda's lanes form)
  // add them in the order of `sums`.
  ICEDEM_HD ICEDEM_INLINE PartnerLoad own_bond(int i, int k, const Kin& self) const {
    const int j = b.bj[k];
    BondState st = b.load(k);
    const BondForce out = evaluate(k, i, j, self, kin(j), st);
    b.store(k, st);
    b.store_partner(k, partner_share(out));  // none with recomputed shares
    return own_share(out);
  }
  ICEDEM_HD ICEDEM_INLINE PartnerLoad contact_lower(int i, int k, const Kin& self) const {
    const int j = nb.l_n[k];
    Vec3f h = nb.spring[k];
    if (dust(i) || dust(j)) {
      nb.spring_next[k] = Vec3f{0.f, 0.f, 0.f};
      return PartnerLoad{{0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, 0.f};
    }
    const BondForce out = physics::contact_update(cp, radius, h, self, kin(j), dt, crushed(i, j));
    nb.spring_next[k] = h;
    return own_share(out);
  }
  ICEDEM_HD ICEDEM_INLINE PartnerLoad contact_higher(int i, int k, const Kin& self) const {
    const int j = nb.l_p[k];
    if (dust(i) || dust(j)) return PartnerLoad{{0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, 0.f};
    Vec3f h = nb.spring[k];
    return partner_share(physics::contact_update(cp, radius, h, kin(j), self, dt, crushed(j, i)));
  }
  // Recomputed shares (physics::kSharesRecomputed): bond k where i is the higher particle,
  // computed again as its owner computes it (the same function, arguments and order, from the
  // state the owner read), i's share taken; the new state is the owner's to write.
  ICEDEM_HD ICEDEM_INLINE PartnerLoad incoming_bond(int i, int k, const Kin& self) const {
    const int o = b.bi[k];
    BondState st = b.load(k);
    return partner_share(evaluate(k, o, i, kin(o), self, st));
  }
  ICEDEM_HD static PartnerLoad own_share(const BondForce& out) {
    return PartnerLoad{out.force_i, out.torque_i, out.crush};
  }
  ICEDEM_HD static void add_own_share(const BondForce& out, Vec3& f, Vec3& t, float& grow) {
    add_partner_share(own_share(out), f, t, grow);
  }

  // The particle's sums in their order: its own bonds, its contacts (as the lower particle,
  // then as the higher one), the legs, water, edge spring, body forces and damping, then (with
  // recomputed shares) the bonds i does not own, in the order and at the place in the sums
  // where the next kick would gather them; then the forces written. `add(n, item, f, t, grow)`
  // adds the shares item(0) .. item(n - 1) in that order; `legs` is the view the structure
  // term records into (the cuda lanes form records from one lane). Everything after the
  // bonds is in `after_bonds`, so that the sums do not depend on how the bonds were computed.
  template <class Add>
  ICEDEM_HD ICEDEM_INLINE void sums(int i, const Kin& self, const StructureView& legs, const Add& add,
                                    bool write) const {
    Vec3 f{0, 0, 0}, t{0, 0, 0};
    float grow = 0.f;  // the crushing this step asks of the particle (the largest of its contacts')
    if (parts & kPartBonds) {
      const int k0 = b.own_start[i];
      add(
          b.own_start[i + 1] - k0, [&](int m) { return own_bond(i, k0 + m, self); }, f, t, grow);
    }
    after_bonds(i, self, legs, add, f, t, grow, write);
  }
  template <class Add>
  ICEDEM_HD ICEDEM_INLINE void after_bonds(int i, const Kin& self, const StructureView& legs, const Add& add, Vec3 f,
                                           Vec3 t, float grow, bool write) const {
    if (parts & kPartContacts) {
      const int c0 = nb.s_jgi[i];
      add(
          nb.s_jgi[i + 1] - c0, [&](int m) { return contact_lower(i, c0 + m, self); }, f, t, grow);
      const int r0 = nb.rev_start[i];
      add(
          nb.rev_start[i + 1] - r0, [&](int m) { return contact_higher(i, nb.rev_slot[r0 + m], self); }, f, t, grow);
    }
    if ((parts & kPartStructure) && legs.n_members > 0) structure_force(legs, sp, radius, self, p.crush[i], grow, f, t);
    const physics::WaterForce wf =
        physics::water_force(water, radius, mass, inertia, self.x, self.v, self.w, p.slab_lo[i], p.slab_hi[i]);
    f += wf.force;
    t += wf.torque;
    // The edge spring's and the external force's arrays are read only where they act.
    const unsigned char fl = p.flags[i];
    if (fl & physics::kParticleEdgeSpring)
      f += physics::edge_spring_force(self.x, self.v - anchor_velocity, p.anchor[i] + anchor_shift,
                                      to_d(p.edge_normal[i]), edge_k, edge_zeta, mass);
    const Vec3 f_ext = (fl & physics::kParticleLoaded) ? p.f_ext[i] : Vec3{0, 0, 0};
    f += physics::body_force(mass, gravity, f_ext, damp_lin, self.v);
    t -= physics::rotational_damping(inertia, damp_rot, self.w);
    if (b.recompute && (parts & kPartBonds)) {
      const int r0 = b.in_start[i];
      add(
          b.in_start[i + 1] - r0, [&](int m) { return incoming_bond(i, b.in_bond[r0 + m], self); }, f, t, grow);
    }
    if (!write) return;
    if (kick.on) return kick_drift_next(i, self, fl, f, t, grow);
    if (grow > 0.f) p.crush_step[i] = grow;  // zero otherwise since the kick (KickDrift)
    p.force[i] = f;
    p.torque[i] = t;
  }
  // The fused kick (recomputed shares: the particle's force is whole when its own sums end):
  // what the next KickDrift would do with this force, in its order, written to the next
  // buffers (the pass's other particles still read x, v, w and the crushed depth): the second
  // half kick of this step, the first of the next, the drift and the crushing asked for. The
  // kinematics are the pass's own (`self`: x, v, w as read at its start), not read again.
  ICEDEM_HD ICEDEM_INLINE void kick_drift_next(int i, const Kin& self, unsigned char fl, Vec3 f, Vec3 t,
                                               float grow) const {
    Vec3 v = self.v, w = self.w;
    physics::half_kick(fl, v, w, f, t, kick.h_m, kick.h_i, kick.drive);
    physics::half_kick(fl, v, w, f, t, kick.h_m, kick.h_i, kick.drive);
    Vec3 x = self.x;
    physics::drift(x, v, dt);
    p.x_next[i] = x;
    p.v_next[i] = v;
    p.w_next[i] = w;
    p.crush_next[i] = grow > 0.f ? crushed_after(p.crush[i], grow, kick.crush_max) : p.crush[i];
  }
  // One item after another, on one thread.
  struct AddInTurn {
    template <class Item>
    ICEDEM_HD ICEDEM_INLINE void operator()(int n, const Item& item, Vec3& f, Vec3& t, float& grow) const {
      for (int m = 0; m < n; ++m) add_partner_share(item(m), f, t, grow);
    }
  };
  // The GPU's form of the pass: one thread a particle, its own bonds one after another
  // (cuda's lanes form spreads a particle's items over a tile of threads).
  ICEDEM_HD void operator()(int i) const { sums(i, kin(i), s, AddInTurn{}, true); }

  // The CPU's form (cpu::Exec::for_each_block): the particles [i0, i1) together. First the
  // bond law over all the bonds they own, in one loop without branches that the compiler
  // turns into vector code; then, in bond order, the bonds that break, have broken or are
  // pulverised; then each particle's sums, in the order of operator(). The same functions
  // compute the same bonds as operator(), so both forms give the same bits
  // (CpuForcePass.BlocksGiveTheBitsOfTheParticleForm).
  int bonds_of(int i0, int i1) const { return (parts & kPartBonds) ? b.own_start[i1] - b.own_start[i0] : 0; }
  // The bond law for every bond of [k0, k1) as if it held (block's first part). The new
  // histories go to the arrays the loads read (kInPlace: gathered shares) or to the other
  // buffer through pointers the compiler knows to be apart (recomputed shares): either way
  // the loop stays vector code. A copy of the views that the stores cannot reach (they could
  // alias *this), so that they stay in registers.
  template <bool kInPlace>
  __attribute__((always_inline)) inline void settle_holding(int k0, int k1, BondBlockScratch& w) const {
    const ParticleStep step = *this;
    const int rows = w.capacity;
    float* __restrict settled = w.out;
    int* __restrict held = w.held;
    float* __restrict next_state = step.b.state_out;
    unsigned char* __restrict next_status = step.b.status_out;
    const Vec3f zero{0.f, 0.f, 0.f};
    // Whether each bond held at the start, as ints: the loop below then combines masks of
    // its floats' width only (a mask of the statuses' bytes would stop the vectoriser).
    for (int k = k0; k < k1; ++k) held[k - k0] = step.b.status[k] != physics::kBondBroken;
      // The loop writes only bond k's rows and scratch, and reads particles it never writes.
#if !defined(__CUDACC__)
#pragma GCC ivdep
#endif
    for (int k = k0; k < k1; ++k) {
      const int q = k - k0;
      const int i = step.b.bi[k], j = step.b.bj[k];
      const BondState st = step.b.load(k);
      BondState nx;
      const BondForce l = step.bond_law(k, i, j, step.kin(i), step.kin(j), st, nx);
      // What bond_step makes of a bond not pulverised that held and still holds.
      const bool keep = (held[q] != 0) & (nx.status != physics::kBondBroken) & !(step.dust(i) | step.dust(j));
      held[q] = keep;
      BondState kept;
      kept.shear = physics::select(keep, nx.shear, st.shear);
      kept.bend = physics::select(keep, nx.bend, st.bend);
      kept.twist = keep ? nx.twist : st.twist;
      kept.r_max = keep ? nx.r_max : st.r_max;
      kept.status = keep ? nx.status : st.status;
      if constexpr (kInPlace)
        BondView::store_into(step.b.state, step.b.status, step.b.n, k, kept);
      else
        BondView::store_into(next_state, next_status, step.b.n, k, kept);
      BondForce o;
      o.force_i = physics::select(keep, l.force_i, zero);
      o.torque_i = physics::select(keep, l.torque_i, zero);
      o.torque_j = physics::select(keep, l.torque_j, zero);
      o.crush = keep ? l.crush : 0.f;
      BondBlockScratch::put(settled, rows, q, o);
    }
  }

  // Inlined into each of the CPU's builds of its caller (cpu::Exec::for_each_block).
  __attribute__((always_inline)) inline void block(int i0, int i1, BondBlockScratch& w) const {
    const int cap = w.capacity;
    const int k0 = b.own_start[i0], k1 = b.own_start[i1];
    if (parts & kPartBonds) {
      // The law for every bond as if it held. A bond that holds and goes on holding (most
      // of them) is settled here: its new history stored, its forces taken. The others keep
      // their history for the pass below. (settle_holding)
      if (b.state_out == b.state)
        settle_holding<true>(k0, k1, w);
      else
        settle_holding<false>(k0, k1, w);
      // Then the rest, in bond order, as the GPU computes them: bonds that break now, broken
      // ones (contacts) and pulverised ones. The law, where bond_step asks for it, gives the
      // bits it gave above. (Written out rather than through `evaluate`: with that form here,
      // one measurement of the CPU pass ran 1.4 times slower.)
      for (int k = k0; k < k1; ++k) {
        const int q = k - k0;
        if (w.held[q]) continue;
        const int i = b.bi[k], j = b.bj[k];
        const Kin self = kin(i), other = kin(j);
        BondState st = b.load(k);
        const BondState start = st;
        const BondForce o =
            bond_step(i, j, self, other, st, [&](BondState& nx) { return bond_law(k, i, j, self, other, start, nx); });
        BondBlockScratch::put(w.out, cap, q, o);
        b.store(k, st);
      }
      // The other particles' shares, for the gather (a loop of its own keeps the one above
      // free of the mode's branch).
      if (!b.recompute)
        for (int k = k0; k < k1; ++k) b.store_partner(k, partner_share(BondBlockScratch::get(w.out, cap, k - k0)));
    }
    for (int i = i0; i < i1; ++i) {
      Vec3 f{0, 0, 0}, t{0, 0, 0};
      float grow = 0.f;
      if (parts & kPartBonds)
        for (int k = b.own_start[i]; k < b.own_start[i + 1]; ++k)
          add_own_share(BondBlockScratch::get(w.out, cap, k - k0), f, t, grow);
      after_bonds(i, kin(i), s, AddInTurn{}, f, t, grow, true);
    }
  }
};

// After ParticleStep: each particle adds the shares of the bonds it does not own.
struct BondGather {
  ParticleView p;
  BondView b;
  ICEDEM_HD void operator()(int i) const {
    if (b.in_start[i] == b.in_start[i + 1]) return;
    Vec3 f = p.force[i], t = p.torque[i];
    const float own = p.crush_step[i];
    float grow = own;
    gather_bond_shares(b, i, f, t, grow);
    p.force[i] = f;
    p.torque[i] = t;
    if (grow > own) p.crush_step[i] = grow;
  }
};

}  // namespace icedem::kernels
