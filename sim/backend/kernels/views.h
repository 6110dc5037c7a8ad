#pragma once
// Raw views of the device arrays that the step's functors read and write, and the run status
// they report. Trivially copyable: a functor holds views, never an owning type.
#include <type_traits>

#include "sim/core/fields.h"
#include "sim/physics/bond_law.h"
#include "sim/physics/cell_grid.h"
#include "sim/physics/params.h"
#include "sim/physics/structure_contact.h"

namespace icedem::kernels {

using physics::BondForce;
using physics::BondState;
using physics::Kin;
using physics::Vec3;
using physics::Vec3f;

template <class F>
constexpr void check_functor() {
  static_assert(std::is_trivially_copyable_v<F>, "functors must hold raw views only");
}

// One pointer per row of ICEDEM_PARTICLE_FIELDS (x, v, w, f_ext, flags, slab_lo,
// slab_hi, anchor, edge_normal, force, torque), plus the position at the last list build.
struct ParticleView {
#define ICEDEM_VIEW_POINTER(name, T, init, use, rw, doc) T* name;
  ICEDEM_PARTICLE_FIELDS(ICEDEM_VIEW_POINTER)
#undef ICEDEM_VIEW_POINTER
  Vec3f* x_ref;
  // The fused kick's next x, v, w and crushed depth (physics::SimParams::fused_kick; null
  // without it): written by the force pass, current after it.
  Vec3* x_next;
  Vec3* v_next;
  Vec3* w_next;
  float* crush_next;
  int n;
};

constexpr int kMaxLegs = 8;

// Leg members bucketed in a uniform 3-D grid so that a particle tests only the members
// whose (inflated) bounding boxes overlap its bucket.
struct StructureView {
  const physics::Member* members;
  const int* bucket_start;  // buckets + 1
  const int* bucket_members;
  physics::GridParams grid;
  const Vec3* leg_offset;  // rigid displacement of each leg (compliant legs)
  const Vec3* leg_velocity;
  long long* load_sums;  // [leg * 6 + c], fixed point: F (3) and M about `reference` (3) on legs
  Vec3 reference;
  int n_members;
  int n_legs;
  int record;
};

// What a bond's owner computed for the particle at its other end: force and torque on j.
struct PartnerLoad {
  Vec3f force;
  Vec3f torque;
  float crush;  // m, the crushing the bond asks of j (BondForce::crush)
};

// Bonds (i < j, sorted by i). With gathered shares (physics::kSharesGathered) each bond is
// computed once a step, by its owner i, which updates the state in place (state_out = state)
// and leaves j's share in `partner`; j gathers it afterwards (BondGather, or the next kick).
// With recomputed shares j computes the bond again from the same state, and i writes the new
// state to the other buffer (state_out, current after the pass). Bonds owned by i are
// [own_start[i], own_start[i + 1]); `in_bond` lists, row by row (CSR over `in_start`), the
// bonds whose j is the particle, in bond order. Per-bond data is held field by field: field c
// of bond k at [c * n + k], so that a warp's loads coalesce whatever bond each lane is at.
struct BondView {
  const int* bi;
  const int* bj;
  const double* rest;
  const float* strength;      // the bond's strengths over the ice's (BondPair::strength)
  float* state;               // kBondStateFloats x n (ICEDEM_BOND_STATE_FLOATS): read
  unsigned char* status;      // BondStatus per bond: read
  float* state_out;           // written by the force pass: `state` itself, or the other buffer
  unsigned char* status_out;  // likewise
  float* partner;             // kPartnerFloats x n (gathered shares only)
  const int* own_start;       // particles + 1
  const int* in_start;        // particles + 1
  const int* in_bond;
  int n;
  int recompute;  // physics::kSharesRecomputed: j computes its shares itself

  ICEDEM_HD BondState load(int k) const {
    const float* f = state + k;
    BondState s;
    int c = 0;
#define ICEDEM_LOAD_FLOAT(member) s.member = f[(c++) * n];
    ICEDEM_BOND_STATE_FLOATS(ICEDEM_LOAD_FLOAT)
#undef ICEDEM_LOAD_FLOAT
    s.status = status[k];
    return s;
  }
  ICEDEM_HD void store(int k, const BondState& s) const { store_into(state_out, status_out, n, k, s); }
  // Bond k's state into the arrays at `f` and `st` (of n bonds, field by field).
  ICEDEM_HD static void store_into(float* f, unsigned char* st, int n, int k, const BondState& s) {
    f += k;
    int c = 0;
#define ICEDEM_STORE_FLOAT(member) f[(c++) * n] = s.member;
    ICEDEM_BOND_STATE_FLOATS(ICEDEM_STORE_FLOAT)
#undef ICEDEM_STORE_FLOAT
    st[k] = s.status;
  }
  ICEDEM_HD bool broken(int k) const { return status[k] == physics::kBondBroken; }
  ICEDEM_HD void store_partner(int k, const PartnerLoad& l) const {
    if (recompute) return;
    float* f = partner + k;
    f[0] = l.force.x;
    f[n] = l.force.y;
    f[2 * n] = l.force.z;
    f[3 * n] = l.torque.x;
    f[4 * n] = l.torque.y;
    f[5 * n] = l.torque.z;
    f[6 * n] = l.crush;
  }
  ICEDEM_HD PartnerLoad load_partner(int k) const {
    const float* f = partner + k;
    return {Vec3f{f[0], f[n], f[2 * n]}, Vec3f{f[3 * n], f[4 * n], f[5 * n]}, f[6 * n]};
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
// double-buffered; the reverse rows give each particle the slots where it is L_n, so that
// it can compute those pairs itself.
struct NeighborView {
  unsigned* cell_key;  // per particle, then sorted
  int* sorted_id;
  int* cell_start;      // I_p^min per cell (Fig. 7b), -1 when empty
  int* cell_end;        // I_p^max + 1 per cell
  int* n_jgi;           // count of neighbours j > i
  int* s_jgi;           // n + 1 entries: s_jgi[i + 1] = sum_{m <= i} n_jgi[m] (eq. 2)
  int* l_p;             // L_p[I_list] = i
  int* l_n;             // L_n[I_list] = j
  const Vec3f* spring;  // tangential contact history per slot, read
  Vec3f* spring_next;   // written by the slot's owner (L_p)
  int* rev_count;       // per particle: slots where it is L_n
  int* rev_start;       // n + 1
  int* rev_slot;
  int max_nei;
  int capacity;  // slots allocated
};

// Host-visible run status, written by the check and build functors.
enum StepError : int {
  kErrorNone = 0,
  kErrorNonFinite = 1,  // a particle's position or velocity is not finite
  kErrorTooFast = 2,    // a particle moves faster than the blow-up limit
  kErrorNeighbors = 3,  // a particle has more neighbours than max_neighbors
  kErrorListSlots = 4,  // the list build needs more slots than are allocated
};
// The fastest particle after the ramp as the check that found it saw it (FastestParticle).
struct FastestReading {
  double time;        // simulated time of the check, s
  double x[3], v[3];  // m, m/s
  float crushed_depth;
  int particle, bonds, intact_bonds;  // its bonds at the start, those not broken at the check
};
static_assert(sizeof(FastestReading) == 72, "FastestReading has no padding");

struct StepStatus {
  int rebuild;         // 1: some particle may soon leave its skin
  int error;           // StepError
  int error_particle;  // first offending particle, -1 none
  int max_count;       // largest per-particle neighbour count seen at the last build
  int list_total;      // slots used by the last build
  // The run's extremes so far, as the bits of non-negative floats (whose order the ints keep):
  // the largest particle speed (m/s), the same once the drive's ramp has ended, and the
  // largest height of a particle centre above the waterline (m). Kept across resets.
  int max_speed_bits, max_speed_after_ramp_bits, max_height_bits;
  // Which particle moved fastest after the ramp: its speed's bits above its index (the
  // largest key is the fastest particle, the highest index among equal speeds).
  unsigned long long fastest_after_ramp;
  // The key of the reading below, taken by the check that found it (ReadFastest).
  unsigned long long fastest_read;
  FastestReading fastest;
};
static_assert(sizeof(StepStatus) == 120, "the fields table's status row is 120 bytes");

ICEDEM_HD ICEDEM_INLINE unsigned long long fastest_key(int speed_bits, int particle) {
  return (static_cast<unsigned long long>(static_cast<unsigned>(speed_bits)) << 32) | static_cast<unsigned>(particle);
}
ICEDEM_HD ICEDEM_INLINE int fastest_particle_of(unsigned long long key) {
  return static_cast<int>(key & 0xffffffffull);
}

}  // namespace icedem::kernels
