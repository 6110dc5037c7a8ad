#pragma once
// The contract between a stepper, the VTK files and the renderer: what the render buffers
// hold and how a bond's state is coded for the bond shader (shaders/bond.frag). Plain data
// and ICEDEM_HD functions only, so the step's PackRender, the VTK writer, `icedem render`
// and the renderer all use the one definition.
#include "sim/physics/hd.h"

namespace icedem::render_contract {

// Colour of a particle: what its key (one float a particle) holds.
enum class ColorMode : int {
  kBondState = 0,  // the largest damage of its bonds, [0, 1]
  kFloe = 1,       // its floe label: the smallest particle index of its floe (device and VTK alike)
  kSpeed = 2,      // |v|, m/s
  kDepth = 3,      // water level minus z, m
};

// Layout of the render buffers written by Stepper::pack_render: pos_radius holds
// kPosRadiusFloats floats a particle (x, y, z relative to `origin`, radius; the radius
// negated while the particle's floe touches two legs or more, at the latest jam count: the
// film highlights it), key one float a particle, bond_state one float a bond (bond_code).
inline constexpr int kPosRadiusFloats = 4;
struct RenderBuffers {
  float* pos_radius;
  float* key;
  float* bond_state;
};

// Bond status values (physics::BondStatus).
inline constexpr int kStatusIntact = 0, kStatusSoftening = 1, kStatusBroken = 2;

// Damage of a bond in [0, 1]: 1 when broken, else the progress of its peak ratio
// r = delta_max / delta_crit (the larger mode's, physics::BondState::r_max) along the
// softening branch of eq. (1), (r - 1) / (delta_f / delta_crit - 1), clamped.
ICEDEM_HD ICEDEM_INLINE float bond_damage(int status, double r, double soft_ratio) {
  if (status == kStatusBroken) return 1.f;
  const double d = (r - 1.0) / (soft_ratio - 1.0);
  return static_cast<float>(d < 0.0 ? 0.0 : (d > 1.0 ? 1.0 : d));
}

// A bond's code for the bond shader: its damage while intact, 1 + damage while softening,
// 2 + the frame it broke at once broken. `previous`: the bond's code at the last frame (it
// keeps the frame of breaking), `frame`: this frame's number.
ICEDEM_HD ICEDEM_INLINE float bond_code(int status, float damage, float previous, float frame) {
  if (status == kStatusBroken) return previous >= 2.f ? previous : 2.f + frame;
  return damage + (status == kStatusSoftening ? 1.f : 0.f);
}

}  // namespace icedem::render_contract
