#pragma once
// Render packing (sim/render_contract.h) into buffers on the stepper's device: a CUDA-GL
// mapping, or scratch buffers copied back for the upload path.
#include <algorithm>
#include <vector>

#include "sim/backend/kernels/render.h"
#include "sim/backend/stepper.h"

namespace icedem::units {

template <class Exec>
class RenderPacker {
  template <class T>
  using Buf = typename Exec::template Buffer<T>;

 public:
  explicit RenderPacker(Exec& exec) : exec_(exec) {}

  void pack(const RenderPack& r, kernels::ParticleView pv, const kernels::BondView& b, const int* floe,
            const int* jammed, const physics::SimParams& p) {
    exec_.for_each(std::max(pv.n, b.n), kernels::PackRender{pv,
                                                            b,
                                                            {r.pos_radius, r.key, r.bond_state},
                                                            floe,
                                                            jammed,
                                                            r.origin,
                                                            p.particle.radius,
                                                            p.bond.soft_ratio,
                                                            p.water.level,
                                                            r.mode,
                                                            r.frame});
  }

  // The same into host arrays; `bonds` keeps its codes between calls (the frame of breaking).
  template <class PackOnDevice>
  void pack_host(std::vector<float>& pos, std::vector<float>& key, std::vector<float>& bonds, int n, int nbonds,
                 PackOnDevice&& pack_on_device) {
    pos.resize(static_cast<std::size_t>(render_contract::kPosRadiusFloats) * n);
    key.resize(n);
    if (bonds.size() != static_cast<std::size_t>(nbonds)) bonds.assign(nbonds, 0.f);
    scratch(n, nbonds);
    bonds_.upload_into(bonds);
    pack_on_device(render_contract::RenderBuffers{pos_.data(), key_.data(), bonds_.data()});
    pos_.download(pos);
    key_.download(key);
    if (nbonds) {
      bonds_.download(bonds);
      bonds.resize(nbonds);
    }
  }
  render_contract::RenderBuffers scratch(int n, int nbonds) {
    const std::size_t np = static_cast<std::size_t>(render_contract::kPosRadiusFloats) * n;
    if (pos_.size() != np) pos_.resize(np);
    if (key_.size() != static_cast<std::size_t>(n)) key_.resize(n);
    const std::size_t nb = std::max(nbonds, 1);
    if (bonds_.size() != nb) bonds_.resize(nb);
    return {pos_.data(), key_.data(), bonds_.data()};
  }

  std::size_t device_bytes() const { return pos_.bytes() + key_.bytes() + bonds_.bytes(); }

 private:
  Exec& exec_;
  Buf<float> pos_, key_, bonds_;
};

}  // namespace icedem::units
