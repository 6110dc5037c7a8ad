#pragma once
// Host-side particle and bond data (structure of arrays, SI units). Built by sim/core/
// builders, uploaded to a Stepper, and filled back by Stepper::download.
#include <cstdint>
#include <vector>

#include "sim/physics/bond_law.h"
#include "sim/physics/vec.h"

namespace icedem {

enum ParticleFlag : std::uint8_t {
  kParticleFree = 0,
  kParticleFixed = 1,   // velocity prescribed (held), not integrated
  kParticleDriven = 2,  // horizontal velocity set to the drive velocity, vertical free
  kParticleHeldZ = 4,   // vertical velocity prescribed (kept), horizontal motion and spin free
};

struct BondPair {
  int i, j;     // i < j
  double rest;  // rest length L0, m
};

struct HostState {
  std::vector<physics::Vec3> x, v, w;  // position, velocity, angular velocity
  std::vector<physics::Quat> q;        // orientation
  std::vector<physics::Vec3> f_ext;    // external force, N (tests, loads)
  std::vector<std::uint8_t> flags;
  std::vector<float> slab_lo, slab_hi;      // plate buoyancy slab below/above the centre, m
  std::vector<physics::Vec3> anchor;        // far-field edge spring anchor
  std::vector<physics::Vec3f> edge_normal;  // edge spring direction, zero when none
  std::vector<physics::Vec3> force, torque;  // last computed totals (filled by download)
  std::vector<BondPair> bonds;               // sorted by (i, j)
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
