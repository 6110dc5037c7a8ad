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

namespace icedem::kernels {

using physics::BondForce;
using physics::BondState;
using physics::Kin;
using physics::Quat;
using physics::Vec3;
using physics::Vec3f;

struct ParticleView {
  Vec3 *x, *v, *w, *x_ref, *f, *t;
  const Vec3* f_ext;
  Quat* q;
  const unsigned char* flags;
  int n;
};

struct BondView {
  const int* bi;
  const int* bj;
  const double* rest;
  BondState* state;
  BondForce* force;
  const int* first_start;  // CSR by i: bonds [first_start[i], first_start[i+1]) have bi == i
  const int* rev_start;    // CSR by j: rev_ids[rev_start[j] .. rev_start[j+1]) have bj == j
  const int* rev_ids;
  int n;
};

// Half neighbour list of the paper (Table 1): row i holds the j > i within the cut-off.
struct NeighborView {
  unsigned* cell_key;    // per particle, then sorted
  int* sorted_id;
  int* cell_start;       // I_p^min per cell (Fig. 7b), -1 when empty
  int* cell_end;         // I_p^max + 1 per cell
  int* a_nei;            // A_nei[i, I_nei], n x max_nei
  int* n_jgi;            // count of neighbours j > i
  int* s_jgi;            // n + 1 entries: s_jgi[i + 1] = sum_{m <= i} n_jgi[m] (eq. 2)
  int* l_p;              // L_p[I_list] = i
  int* l_n;              // L_n[I_list] = j
  int* pair_bond;        // bond id of the pair, -1 when unbonded
  Vec3f* spring;         // tangential contact history per slot
  BondForce* pair_force;
  int* rev_count;        // per particle: slots where it is L_n
  int* rev_start;        // n + 1
  int* rev_slot;
  int max_nei;
};

struct OldList {
  const int* s_jgi;
  const int* l_n;
  const Vec3f* spring;
};

// Host-visible run status, written by the check and build functors.
struct StepStatus {
  int rebuild;          // 1: some particle may soon leave its skin
  int error;            // 0 none, 1 non-finite state, 2 speed above the blow-up limit, 3 list overflow
  int error_particle;   // first offending particle, -1 none
  int max_count;        // largest per-particle neighbour count seen at the last build
};

template <class F>
constexpr void check_functor() {
  static_assert(std::is_trivially_copyable_v<F>, "functors must hold raw views only");
}

// First half kick and drift (velocity Verlet): v += dt/2 F/m, x += dt v.
struct KickDrift {
  ParticleView p;
  double dt, inv_m, inv_i;
  ICEDEM_HD void operator()(int i) const {
    if (!(p.flags[i] & 1)) {
      p.v[i] += (0.5 * dt * inv_m) * p.f[i];
      p.w[i] += (0.5 * dt * inv_i) * p.t[i];
    }
    p.x[i] += dt * p.v[i];
    p.q[i] = physics::integrate_orientation(p.q[i], p.w[i], dt);
  }
};

// Bond forces, one bond per element (eq. 1 damage update inside bond_update).
struct BondForces {
  ParticleView p;
  BondView b;
  physics::BondParams bp;
  double dt;
  ICEDEM_HD void operator()(int k) const {
    const int i = b.bi[k], j = b.bj[k];
    const Kin a{p.x[i], p.v[i], p.w[i]}, c{p.x[j], p.v[j], p.w[j]};
    b.force[k] = physics::bond_update(bp, b.rest[k], b.state[k], a, c, dt);
  }
};

// Contact forces for row i of the half list; slots of intact bonds are skipped.
struct ContactForces {
  ParticleView p;
  NeighborView nb;
  const BondState* bond_state;
  physics::ContactParams cp;
  double radius, dt;
  ICEDEM_HD void operator()(int i) const {
    const int end = nb.s_jgi[i + 1];
    for (int k = nb.s_jgi[i]; k < end; ++k) {
      const int bid = nb.pair_bond[k];
      if (bid >= 0 && bond_state[bid].status != physics::kBondBroken) {
        nb.pair_force[k] = BondForce{{0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}};
        continue;
      }
      const int j = nb.l_n[k];
      const Kin a{p.x[i], p.v[i], p.w[i]}, c{p.x[j], p.v[j], p.w[j]};
      nb.pair_force[k] = physics::contact_update(cp, radius, nb.spring[k], a, c, dt);
    }
  }
};

// Gathers each particle's bond and contact forces in a fixed order (deterministic, no
// float atomics), adds gravity, external and damping forces, then the second half kick.
struct GatherKick {
  ParticleView p;
  BondView b;
  NeighborView nb;
  Vec3 gravity;
  double mass, inertia, damp_lin, damp_rot, dt;
  ICEDEM_HD void operator()(int i) const {
    Vec3 f{0, 0, 0}, t{0, 0, 0};
    for (int k = b.first_start[i]; k < b.first_start[i + 1]; ++k) {
      f += to_d(b.force[k].force_i);
      t += to_d(b.force[k].torque_i);
    }
    for (int r = b.rev_start[i]; r < b.rev_start[i + 1]; ++r) {
      const int k = b.rev_ids[r];
      f -= to_d(b.force[k].force_i);
      t += to_d(b.force[k].torque_j);
    }
    for (int k = nb.s_jgi[i]; k < nb.s_jgi[i + 1]; ++k) {
      f += to_d(nb.pair_force[k].force_i);
      t += to_d(nb.pair_force[k].torque_i);
    }
    for (int r = nb.rev_start[i]; r < nb.rev_start[i + 1]; ++r) {
      const int k = nb.rev_slot[r];
      f -= to_d(nb.pair_force[k].force_i);
      t += to_d(nb.pair_force[k].torque_j);
    }
    f += mass * gravity + p.f_ext[i] - (mass * damp_lin) * p.v[i];
    t -= (inertia * damp_rot) * p.w[i];
    p.f[i] = f;
    p.t[i] = t;
    if (!(p.flags[i] & 1)) {
      p.v[i] += (0.5 * dt / mass) * f;
      p.w[i] += (0.5 * dt / inertia) * t;
    }
  }
};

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

// Paper step 2: search the 27 cells around i, record neighbours j > i in A_nei and their
// count n_jgi[i].
struct CountNeighbors {
  const Vec3* x;
  NeighborView nb;
  physics::GridParams g;
  double cutoff2;
  StepStatus* status;
  ICEDEM_HD void operator()(int i) const {
    int cx, cy, cz;
    physics::cell_coords(g, x[i], cx, cy, cz);
    int count = 0;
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
            if (count < nb.max_nei) nb.a_nei[i * nb.max_nei + count] = j;
            ++count;
          }
        }
      }
    }
    if (count > nb.max_nei) {
      physics::atomic_max(&status->max_count, count);
      physics::atomic_cas(&status->error_particle, -1, i);
      status->error = 3;
      count = nb.max_nei;
    }
    nb.n_jgi[i] = count;
  }
};

// Paper Table 1 with eq. (3): I_list = s_jgi[i-1] + I_nei; L_p = i, L_n = j. Also looks up
// the pair's bond, carries the tangential history over from the previous list, and counts
// the slots where each particle is L_n (for the gather).
struct FillList {
  NeighborView nb;
  BondView b;
  OldList old;
  ICEDEM_HD void operator()(int i) const {
    const int base = nb.s_jgi[i];
    const int cnt = nb.n_jgi[i];
    for (int m = 0; m < cnt; ++m) {
      const int slot = base + m;
      const int j = nb.a_nei[i * nb.max_nei + m];
      nb.l_p[slot] = i;
      nb.l_n[slot] = j;
      int bid = -1;
      for (int k = b.first_start[i]; k < b.first_start[i + 1]; ++k)
        if (b.bj[k] == j) bid = k;
      nb.pair_bond[slot] = bid;
      Vec3f h{0.f, 0.f, 0.f};
      for (int k = old.s_jgi[i]; k < old.s_jgi[i + 1]; ++k)
        if (old.l_n[k] == j) h = old.spring[k];
      nb.spring[slot] = h;
      physics::atomic_add(&nb.rev_count[j], 1);
    }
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

struct ResetStatus {
  StepStatus* status;
  ICEDEM_HD void operator()(int) const { *status = StepStatus{0, 0, -1, 0}; }
};

struct StoreReference {
  ParticleView p;
  ICEDEM_HD void operator()(int i) const { p.x_ref[i] = p.x[i]; }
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
    const double disp = physics::norm(x - p.x_ref[i]) + speed * lookahead_time;
    if (disp > half_skin) physics::atomic_max(&status->rebuild, 1);
  }
};

}  // namespace icedem::kernels
