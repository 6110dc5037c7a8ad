#pragma once
// Kernel of the render packing (sim/render_contract.h): particles and bonds in one launch.
#include "sim/backend/kernels/views.h"
#include "sim/render_contract.h"

namespace icedem::kernels {

ICEDEM_HD ICEDEM_INLINE float bond_damage(const BondState& s, double soft_ratio) {
  return render_contract::bond_damage(s.status, s.r_max, soft_ratio);
}

struct PackRender {
  ParticleView p;
  BondView b;
  render_contract::RenderBuffers out;
  const int* floe;    // kFloe
  const int* jammed;  // per particle, 1: its floe touches two legs or more (null: none known)
  Vec3 origin;
  double radius, soft_ratio, level;
  render_contract::ColorMode mode;
  float frame;
  ICEDEM_HD void operator()(int k) const {
    using render_contract::ColorMode;
    if (k < p.n) {
      const Vec3 x = p.x[k] - origin;
      float* pr = out.pos_radius + render_contract::kPosRadiusFloats * k;
      pr[0] = static_cast<float>(x.x);
      pr[1] = static_cast<float>(x.y);
      pr[2] = static_cast<float>(x.z);
      pr[3] = static_cast<float>(jammed && jammed[k] ? -radius : radius);  // render_contract: < 0 jammed
      float v = 0.f;
      if (mode == ColorMode::kBondState) {
        for_each_bond(b, k, [&](int bond, int) { v = fmaxf(v, bond_damage(b.load(bond), soft_ratio)); });
      } else if (mode == ColorMode::kFloe) {
        v = static_cast<float>(floe[k]);
      } else if (mode == ColorMode::kSpeed) {
        v = static_cast<float>(physics::norm(p.v[k]));
      } else if (mode == ColorMode::kDepth) {
        v = static_cast<float>(level - p.x[k].z);
      }
      out.key[k] = v;
    }
    if (k < b.n) {
      const BondState s = b.load(k);
      out.bond_state[k] = render_contract::bond_code(s.status, bond_damage(s, soft_ratio), out.bond_state[k], frame);
    }
  }
};

}  // namespace icedem::kernels
