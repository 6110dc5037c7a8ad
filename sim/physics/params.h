#pragma once
// Plain-data parameters read by the kernels. SI units throughout.
#include <cstring>
#include <initializer_list>

#include "sim/physics/vec.h"
#include "sim/physics/water.h"

namespace icedem::physics {

// Parallel bond (Potyondy & Cundall 2004) with the linear-softening fracture law of
// the paper's eq. (1) (Paavilainen et al. 2011). See docs/model.md, "Bonds".
struct BondParams {
  double kn;          // normal stiffness per unit area, Pa/m (E_b / L0)
  double ks;          // shear stiffness per unit area, Pa/m (G_b / L0)
  double radius;      // bond radius R_b, m
  double area;        // pi R_b^2, m^2
  double inertia;     // pi R_b^4 / 4, m^4 (bending)
  double polar;       // pi R_b^4 / 2, m^4 (twist)
  double sigma_t;     // tensile strength of the bond, Pa
  double sigma_c;     // compressive strength of the bond, Pa
  double tau;         // shear strength of the bond, Pa
  double soft_ratio;  // delta_f / delta_crit (1.5 in the paper)
  // Viscous part of each spring (docs/model.md, "Bond damping"): c = 2 zeta sqrt(k m_eff)
  // for the two-particle mode of that spring.
  double damp_n;  // normal, N s/m
  double damp_s;  // shear, N s/m
  double damp_b;  // bending, N m s/rad
  double damp_t;  // twist, N m s/rad
  // The contact law a compressed bond never pushes less than (docs/model.md, "Bonds in
  // compression"): the same k_c and c_n as ContactParams, over the reach 2R.
  double contact_kn;      // N/m
  double contact_damp_n;  // N s/m
  double contact_reach;   // 2R, m
  double crush_force;     // N, as ContactParams::crush_force
};

// Linear spring-dashpot contact with Coulomb friction (Cundall & Strack 1979).
struct ContactParams {
  double kn;        // normal stiffness, N/m
  double kt;        // tangential stiffness, N/m
  double damp_n;    // normal damping coefficient, N s/m (from restitution)
  double damp_t;    // tangential damping coefficient, N s/m
  double friction;  // Coulomb coefficient, ice-ice
  // Crushing limit (docs/model.md, "Crushing"): the largest normal force a contact pushes with
  // (crushing_factor x the bond's compressive peak sigma_c,b A); beyond it the pair's crushed
  // depths grow instead. 0: no limit.
  double crush_force;  // N
};

// Uniform grid for the cell sort (paper, step 1). Cells slightly larger than the
// neighbour cut-off; positions outside are clamped to the border cells.
struct GridParams {
  Vec3 origin;
  double cell;  // edge length, m
  int nx, ny, nz;
};

struct ParticleParams {
  double radius;   // m (equal spheres)
  double mass;     // kg
  double inertia;  // 2/5 m R^2, kg m^2
};

struct StepParams {
  double dt;
  Vec3 gravity;
  double damp_lin;            // mass-proportional translational damping, 1/s (quasi-static runs)
  double damp_rot;            // rotational damping, 1/s
  double skin;                // Verlet skin, m: cut-off = 2R + skin
  double vmax_abort;          // a speed above this is a blow-up, m/s
  Vec3 drive_velocity;        // horizontal velocity imposed on driven particles, m/s
  double drive_ramp;          // s: the drive speed rises linearly from zero over this time
  double edge_stiffness;      // far-field ice beyond the sheet's lateral edges: N/m per unit of a
                              // particle's |edge_normal| (docs/model.md, "Boundaries")
  double edge_damping_ratio;  // of 2 sqrt(k m) for each particle's share k
};

// Ice-steel contact of a sphere with a rigid leg member.
struct StructureParams {
  double kn;           // normal stiffness, N/m
  double damp_n;       // N s/m
  double damp_t;       // tangential viscous coefficient, N s/m (regularised Coulomb)
  double friction;     // ice-steel Coulomb coefficient
  double crush_force;  // N: the crushing limit (ContactParams::crush_force); 0: none (calibration fixtures)
};

// Who computes the share of a bond that its higher particle takes (docs/model.md, "Bond shares").
enum BondShares : int {
  // The bond's owner (its lower particle) computes the bond once, stores its new history in
  // place and leaves the other particle's share in the bond's row, gathered by the next kick.
  kSharesGathered = 0,
  // The other particle computes the bond again, from the same history and kinematics with the
  // same arguments in the same order, and takes its share at once; the owner writes the new
  // history to a second buffer, current after the pass. No shares are stored.
  kSharesRecomputed = 1,
  // Each backend's faster mode for the state's size (bond_shares_on): on CUDA recomputed from
  // 2e5 particles on, where the second evaluation costs less than the 56 B a bond it saves
  // (1.08 times on the truss scene, H100), gathered below (1.04-1.26 times); gathered on the
  // CPU, where recomputing costs 2.7 times (docs/performance.md).
  kSharesAuto = 2,
};

// The scene key's word for a mode (numerics.bond_shares).
inline const char* bond_shares_name(BondShares s) {
  return s == kSharesRecomputed ? "recomputed" : s == kSharesGathered ? "gathered" : "auto";
}
// The mode a word names (the inverse of bond_shares_name); false for any other word.
inline bool bond_shares_from_name(const char* w, BondShares& out) {
  for (const BondShares s : {kSharesAuto, kSharesGathered, kSharesRecomputed})
    if (std::strcmp(w, bond_shares_name(s)) == 0) {
      out = s;
      return true;
    }
  return false;
}

struct SimParams {
  ParticleParams particle;
  BondParams bond;
  ContactParams contact;
  GridParams grid;
  StepParams step;
  WaterParams water;
  StructureParams structure;
  int max_neighbors;  // most neighbours j > i a particle may list; more stops the run (a runaway state)
  BondShares bond_shares = kSharesAuto;
  // CUDA threads that compute one particle's force pass together (a power of two up to
  // kMaxParticleLanes; 0: auto, by the state's size: particle_lanes_on). Their items (bonds,
  // contacts) are spread over the lanes and added in the one-thread order, so the width moves
  // no result. The CPU runs its block form whatever the width.
  int particle_lanes = 0;
  // With recomputed shares, the force pass also takes the next step's kick and drift (each
  // particle's force is whole when its own sums end), into second buffers of x, v, w and the
  // crushed depth: one pass a step instead of the kick's and the force pass's, the same bits
  // (docs/performance.md, "The kick fused into the force pass"). Ignored with gathered shares.
  bool fused_kick = true;
};

inline constexpr int kMaxParticleLanes = 32;  // a warp
// Whether w is a width particle_lanes takes: 0 (auto) or a power of two up to a warp.
inline bool particle_lanes_valid(int w) { return w == 0 || (w > 0 && w <= kMaxParticleLanes && (w & (w - 1)) == 0); }

}  // namespace icedem::physics
