#pragma once
// Whole particles with their bonds and contacts, packed from a stepper's snapshot and
// unpacked into a new numbering: what domain decomposition (particles leaving one GPU's
// domain for another's) and compaction (dropping particles) call. Every particle array of
// sim/core/fields.h marked kMigrate travels.
#include <span>
#include <utility>
#include <vector>

#include "sim/backend/stepper.h"

namespace icedem {

struct ParticlePacket {
  std::vector<int> ids;               // the particles' indices in the source
  HostState particles;                // their particle arrays (no bonds)
  std::vector<physics::Vec3f> x_ref;  // position at the last list build
  std::vector<BondPair> bonds;        // bonds with an end among them, source indices
  std::vector<physics::BondState> bond_state;
  std::vector<std::pair<int, int>> contacts;  // list slots (L_p, L_n) with an end among them, source indices
  std::vector<physics::Vec3f> springs;        // their tangential histories
};

// `bonds`: the source's bond pairs (a snapshot's state.bonds, or the HostState's). Throws
// std::invalid_argument on an index out of range or given twice.
ParticlePacket pack(const StepperSnapshot& s, const std::vector<BondPair>& bonds, std::span<const int> ids);

// The particles of the packets numbered in the packets' order (packet 0's first), with the
// bonds and contacts both of whose ends arrived, each once, sorted as the backends need
// (bonds by (i, j); contacts by (L_p, L_n), a history negated where its pair's order flipped).
struct Unpacked {
  HostState state;
  std::vector<physics::Vec3f> x_ref;
  std::vector<std::pair<int, int>> contacts;
  std::vector<physics::Vec3f> springs;
};
Unpacked unpack(std::span<const ParticlePacket> packets);

}  // namespace icedem
