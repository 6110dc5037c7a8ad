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

  // The pair's crushed depths, summed in the pair's order (i < j) so both particles get the
  // same sum and so the same force.
  ICEDEM_HD float crushed(int lo, int hi) const { return p.crush[lo] + p.crush[hi]; }
  ICEDEM_HD bool dust(int k) const { return physics::pulverised(p.crush[k], radius); }
  ICEDEM_HD void bonds(int i, const Kin& self, Vec3& f, Vec3& t, float& grow) const {
    for (int k = b.own_start[i]; k < b.own_start[i + 1]; ++k) {
      const int j = b.bj[k];
      const Kin other{p.x[j], p.v[j], p.w[j]};
      const float c = crushed(i, j);
      const bool gone = dust(i) || dust(j);
      BondState st = b.load(k);
      BondForce out{};
      if (gone && st.status != physics::kBondBroken) {  // pulverised ice holds nothing together
        st.status = physics::kBondBroken;
        st.shear = Vec3f{0.f, 0.f, 0.f};
      }
      if (st.status != physics::kBondBroken) {
        out = physics::bond_update(bp, b.rest[k], st, self, other, dt, c);
        if (st.status == physics::kBondBroken) st.shear = Vec3f{0.f, 0.f, 0.f};  // the contact starts unloaded
      }
      if (st.status == physics::kBondBroken && !gone)
        out = physics::contact_update(cp, radius, st.shear, self, other, dt, c);
      b.store(k, st);
      b.store_partner(k, PartnerLoad{Vec3f{-out.force_i.x, -out.force_i.y, -out.force_i.z}, out.torque_j, out.crush});
      f += to_d(out.force_i);
      t += to_d(out.torque_i);
      grow = out.crush > grow ? out.crush : grow;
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
  ICEDEM_HD void operator()(int i) const {
    const Kin self{p.x[i], p.v[i], p.w[i]};
    Vec3 f{0, 0, 0}, t{0, 0, 0};
    float grow = 0.f;  // the crushing this step asks of the particle (the largest of its contacts')
    if (parts & kPartBonds) bonds(i, self, f, t, grow);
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
