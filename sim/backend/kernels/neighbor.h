#pragma once
// Kernels of the paper's neighbour-list algorithm (steps 1-4, Table 1) and of the status
// check that decides when the list is rebuilt.
#include "sim/backend/kernels/views.h"
#include "sim/physics/atomic.h"
#include "sim/physics/cell_grid.h"

namespace icedem::kernels {

struct OldList {
  const int* s_jgi;
  const int* l_n;
  const Vec3f* spring;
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

// How near two particles must be to enter the list: their surfaces within the skin. A
// contact touches at 2R - c_i - c_j (the crushed depths, docs/model.md "Crushing"), so the
// pair is listed within 2R + skin - c_i - c_j; depths only grow, so no pair left out can touch
// before the next build. Pulverised particles touch nothing and are never listed: dust drifts
// through the ice, and listing it would fill the rows of every particle it passes.
struct Reach {
  const float* crush;
  double diameter_plus_skin;  // 2R + skin
  float pulverised_at;        // physics::pulverised_depth(R)
  ICEDEM_HD bool dust(int k) const { return crush[k] >= pulverised_at; }
  ICEDEM_HD double cutoff2(int i, int j) const {
    const double c = diameter_plus_skin - (static_cast<double>(crush[i]) + static_cast<double>(crush[j]));
    return c * c;
  }
};

// Visits the j > i within reach of particle i that share no bond with it, in the order of
// the 27-cell search (paper step 2): cells z, y, x, then sorted position.
template <class Visit>
ICEDEM_HD ICEDEM_INLINE void for_each_candidate(const Vec3* x, const NeighborView& nb, const BondView& b,
                                                const physics::GridParams& g, const Reach& r, int i, Visit&& visit) {
  if (r.dust(i)) return;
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
          if (j <= i || r.dust(j)) continue;
          if (physics::norm2(x[j] - x[i]) >= r.cutoff2(i, j)) continue;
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
  Reach reach;
  StepStatus* status;
  ICEDEM_HD void operator()(int i) const {
    int count = 0;
    for_each_candidate(x, nb, b, g, reach, i, [&count](int) { ++count; });
    if (count > nb.max_nei) {
      physics::atomic_max(&status->max_count, count);
      physics::atomic_cas(&status->error_particle, -1, i);
      status->error = kErrorNeighbors;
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
    if (total > capacity) status->error = kErrorListSlots;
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
  Reach reach;
  ICEDEM_HD void operator()(int i) const {
    const int base = nb.s_jgi[i];
    const int cnt = nb.n_jgi[i];
    int m = 0;
    for_each_candidate(x, nb, b, g, reach, i, [&](int j) {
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

struct ResetStatus {
  StepStatus* status;
  ICEDEM_HD void operator()(int) const {
    StepStatus o = *status;  // the list's size, the extremes and the fastest particle stay
    o.rebuild = 0;
    o.error = 0;
    o.error_particle = -1;
    o.max_count = 0;
    *status = o;
  }
};

// After a check (one thread): where the particle that moved fastest after the ramp is, when
// the check found a new one, with its crushed depth and how many of its bonds still hold.
struct ReadFastest {
  ParticleView p;
  BondView b;
  StepStatus* status;
  double time;
  ICEDEM_HD void operator()(int) const {
    const unsigned long long key = status->fastest_after_ramp;
    if (status->max_speed_after_ramp_bits <= 0 || key == status->fastest_read) return;
    const int i = fastest_particle_of(key);
    FastestReading r{time, {p.x[i].x, p.x[i].y, p.x[i].z}, {p.v[i].x, p.v[i].y, p.v[i].z}, p.crush[i], i, 0, 0};
    auto count = [&](int k) {
      ++r.bonds;
      r.intact_bonds += !b.broken(k);
    };
    if (b.n > 0) {
      for (int k = b.own_start[i]; k < b.own_start[i + 1]; ++k) count(k);
      for (int q = b.in_start[i]; q < b.in_start[i + 1]; ++q) count(b.in_bond[q]);
    }
    status->fastest = r;
    status->fastest_read = key;
  }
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
  double half_skin, lookahead_time, vmax, level;
  int after_ramp;
  ICEDEM_HD void operator()(int i) const {
    const Vec3 x = p.x[i], v = p.v[i];
    const double s = x.x + x.y + x.z + v.x + v.y + v.z + p.w[i].x + p.w[i].y + p.w[i].z;
    if (!(s == s) || s - s != 0.0) {
      if (physics::atomic_cas(&status->error_particle, -1, i) == -1) status->error = kErrorNonFinite;
      return;
    }
    const double speed = physics::norm(v);
    if (speed > vmax) {
      if (physics::atomic_cas(&status->error_particle, -1, i) == -1) status->error = kErrorTooFast;
      return;
    }
    // The extremes: an atomic only where the particle beats the maximum read so far (after the
    // first checks almost none does), so that the check does not queue on three addresses.
    const int speed_bits = physics::float_order_bits(static_cast<float>(speed));
    if (speed_bits > status->max_speed_bits) physics::atomic_max(&status->max_speed_bits, speed_bits);
    if (after_ramp && speed_bits >= status->max_speed_after_ramp_bits) {
      physics::atomic_max(&status->max_speed_after_ramp_bits, speed_bits);
      physics::atomic_max(&status->fastest_after_ramp, fastest_key(speed_bits, i));
    }
    const double height = x.z - level;
    const int height_bits = physics::float_order_bits(static_cast<float>(height));
    if (height > 0 && height_bits > status->max_height_bits) physics::atomic_max(&status->max_height_bits, height_bits);
    const double disp = physics::norm(x - to_d(p.x_ref[i])) + speed * lookahead_time;
    if (disp > half_skin) physics::atomic_max(&status->rebuild, 1);
  }
};

}  // namespace icedem::kernels
