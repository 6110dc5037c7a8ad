#pragma once
// Analysis of the ice on the device: floes (connected components of unbroken bonds, by
// label propagation) and the jamming counts between legs. Buffers are made on first use.
#include <stdexcept>
#include <utility>
#include <vector>

#include "sim/backend/kernels/analysis.h"
#include "sim/backend/stepper.h"

namespace icedem::units {

template <class Exec>
class Analysis {
  template <class T>
  using Buf = typename Exec::template Buffer<T>;

 public:
  Analysis(Exec& exec, int n) : exec_(exec), n_(n) {}

  // Hook along unbroken bonds, then jump to roots, until a sweep changes nothing (the flag
  // is read every 4 sweeps). Every label ends as the smallest index of its component.
  const int* label_floes(const kernels::BondView& b) {
    floe_.resize(n_);
    floe_changed_.resize(1);
    exec_.for_each(n_, kernels::FloeInit{floe_.data()});
    for (int sweep = 0; sweep < 100000; ++sweep) {
      if (sweep % 4 == 0) floe_changed_.zero();
      if (b.n) exec_.for_each(b.n, kernels::FloeHook{b, floe_.data(), floe_changed_.data()});
      exec_.for_each(n_, kernels::FloeJump{floe_.data()});
      exec_.for_each(n_, kernels::FloeJump{floe_.data()});
      if (sweep % 4 == 3) {
        std::vector<int> c;
        floe_changed_.download(c);
        if (!c[0]) return floe_.data();
      }
    }
    throw std::runtime_error("floe labelling did not converge");
  }
  std::vector<int> floe_labels(const kernels::BondView& b) {
    label_floes(b);
    std::vector<int> out;
    floe_.download(out);
    return out;
  }
  const int* floes() { return floe_.data(); }
  // Per particle, from the latest jam count: 1 when its floe touched two legs or more (null
  // before the first count).
  const int* jammed() const { return jammed_.size() ? jammed_.data() : nullptr; }

  JamStats jam_stats(const std::vector<std::pair<double, double>>& zone, double reach, kernels::ParticleView pv,
                     const kernels::BondView& b, const kernels::StructureView& s, double radius) {
    if (zone.size() > static_cast<std::size_t>(kernels::kMaxLegs))
      throw std::invalid_argument("jam zone: at most 8 corners");
    kernels::JamZone z{};
    z.vertices = static_cast<int>(zone.size());
    for (std::size_t k = 0; k < zone.size(); ++k) {
      z.x[k] = zone[k].first;
      z.y[k] = zone[k].second;
    }
    z.reach = reach;
    label_floes(b);
    floe_legs_.resize(n_);
    floe_size_.resize(n_);
    jam_counters_.resize(kernels::kJamCounters);
    floe_legs_.zero();
    floe_size_.zero();
    jam_counters_.zero();
    exec_.for_each(n_, kernels::JamMark{pv, b, s, z, radius, floe_.data(), floe_legs_.data(), floe_size_.data(),
                                        jam_counters_.data()});
    exec_.for_each(n_, kernels::JamFloes{floe_.data(), floe_legs_.data(), floe_size_.data(), jam_counters_.data()});
    jammed_.resize(n_);
    exec_.for_each(n_, kernels::JamFlag{floe_.data(), floe_legs_.data(), jammed_.data()});
    std::vector<int> c;
    jam_counters_.download(c);
    JamStats js;
    js.floes_on_legs = c[0];
    js.jam_particles = c[1];
    js.largest_jam = c[2];
    js.zone_particles = c[3];
    js.zone_broken = c[4];
    return js;
  }

  std::size_t device_bytes() const {
    return floe_.bytes() + floe_changed_.bytes() + floe_legs_.bytes() + floe_size_.bytes() + jam_counters_.bytes() +
           jammed_.bytes();
  }

 private:
  Exec& exec_;
  int n_;
  Buf<int> floe_, floe_changed_, floe_legs_, floe_size_, jam_counters_, jammed_;
};

}  // namespace icedem::units
