#pragma once
// Per-particle constraint flags, one byte a particle (HostState::flags); visible to kernels.
#include <cstdint>

namespace icedem::physics {

enum ParticleFlag : std::uint8_t {
  kParticleFree = 0,
  kParticleFixed = 1,   // velocity prescribed (held), not integrated
  kParticleDriven = 2,  // horizontal velocity set to the drive velocity, vertical free
  kParticleHeldZ = 4,   // vertical velocity prescribed (kept), horizontal motion and spin free
};

}  // namespace icedem::physics
