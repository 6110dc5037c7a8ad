#pragma once
// Host-side particle and bond data (structure of arrays, SI units). Built by sim/core/
// builders, uploaded to a Stepper, and filled back by Stepper::download.
#include <cstdint>
#include <vector>

#include "sim/core/fields.h"
#include "sim/physics/bond_law.h"
#include "sim/physics/vec.h"

namespace icedem {

using physics::kParticleDriven;
using physics::kParticleFixed;
using physics::kParticleFree;
using physics::kParticleHeldZ;
using physics::ParticleFlag;

struct BondPair {
  int i, j;     // i < j
  double rest;  // rest length L0, m
  // The bond's strengths over the ice's (docs/model.md, "Freeze bonds"): 1 for intact ice, a
  // ridge keel's freeze bonds between rubble blocks their own share.
  float strength = 1.0f;
};

// The order the backends keep bonds in: by i, then j.
inline bool bond_before(const BondPair& a, const BondPair& b) { return a.i < b.i || (a.i == b.i && a.j < b.j); }

// Bond pairs column by column: the layout of the device's bond arrays and of checkpoints.
struct BondColumns {
  std::vector<int> i, j;
  std::vector<double> rest;
  std::vector<float> strength;
  static BondColumns of(const std::vector<BondPair>& b);
  // Throws std::invalid_argument when the columns differ in length.
  std::vector<BondPair> pairs() const;
};

struct HostState {
  // One array per row of ICEDEM_PARTICLE_FIELDS (sim/core/fields.h): x, v, w, f_ext, flags,
  // slab_lo, slab_hi, anchor, edge_normal, force, torque.
#define ICEDEM_HOST_ARRAY(name, T, init, use, rw, doc) std::vector<T> name;
  ICEDEM_PARTICLE_FIELDS(ICEDEM_HOST_ARRAY)
#undef ICEDEM_HOST_ARRAY
  std::vector<BondPair> bonds;  // sorted by (i, j)
  std::vector<physics::BondState> bond_state;

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);
  int add_particle(physics::Vec3 pos);
  void add_bond(int i, int j, double rest);
  // Sorts bonds by (i, j) with i < j (the order the backends require).
  void finalize_bonds();
  std::size_t count_bonds(physics::BondStatus s) const;
};

}  // namespace icedem
