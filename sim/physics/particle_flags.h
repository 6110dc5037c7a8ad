#pragma once
// Per-particle constraint flags, one byte a particle (HostState::flags); visible to kernels.
#include <cstdint>

namespace icedem::physics {

enum ParticleFlag : std::uint8_t {
  kParticleFree = 0,
  kParticleFixed = 1,   // velocity prescribed (held), not integrated
  kParticleDriven = 2,  // horizontal velocity set to the drive velocity, vertical free
  kParticleHeldZ = 4,   // vertical velocity prescribed (kept), horizontal motion and spin free
  // Set by the stepper from the particle's arrays when they reach it (force_flags), so that
  // the force pass reads the arrays of these forces only where they act:
  kParticleEdgeSpring = 8,  // has a far-field edge spring (edge_normal non-zero)
  kParticleLoaded = 16,     // has an external force (f_ext non-zero)
};

// `flags` with kParticleEdgeSpring and kParticleLoaded set from the particle's edge normal
// and external force (and cleared where they are zero).
template <class V3, class V3f>
inline std::uint8_t force_flags(std::uint8_t flags, const V3f& edge_normal, const V3& f_ext) {
  std::uint8_t f = flags & ~(kParticleEdgeSpring | kParticleLoaded);
  if (edge_normal.x != 0 || edge_normal.y != 0 || edge_normal.z != 0) f |= kParticleEdgeSpring;
  if (f_ext.x != 0 || f_ext.y != 0 || f_ext.z != 0) f |= kParticleLoaded;
  return static_cast<std::uint8_t>(f);
}

}  // namespace icedem::physics
