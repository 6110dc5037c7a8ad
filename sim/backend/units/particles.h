#pragma once
// The particles and their bonds on the device: one buffer per row of ICEDEM_PARTICLE_FIELDS,
// the bond arrays (field by field) with the rows each particle owns and receives, and the
// integration over them (velocity Verlet, the fused force pass, the bond gather).
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sim/backend/kernels/integrate.h"
#include "sim/backend/stepper.h"

namespace icedem::units {

template <class Exec>
class Particles {
  template <class T>
  using Buf = typename Exec::template Buffer<T>;

 public:
  Particles(Exec& exec, const HostState& s, const physics::SimParams& p)
      : exec_(exec),
        n_(static_cast<int>(s.size())),
        recompute_(p.bond_shares == physics::kSharesRecomputed),
        fused_(recompute_ && p.fused_kick) {
    check_sizes(s);
#define ICEDEM_UPLOAD(name, T, init, use, rw, doc) name##_.upload(s.name);
    ICEDEM_PARTICLE_FIELDS(ICEDEM_UPLOAD)
#undef ICEDEM_UPLOAD
    upload_force_flags(s);
    force_.zero();  // the set-up force pass computes them
    torque_.zero();
    x_ref_.resize(n_);
    if (fused_) {
      x_next_.resize(n_);
      v_next_.resize(n_);
      w_next_.resize(n_);
      crush_next_.resize(n_);
    }
    if (p.water.enabled && p.water.model == physics::kBuoyancyPlate)
      for (int i = 0; i < n_; ++i)
        if (!(s.slab_lo[i] + s.slab_hi[i] > 0.f))
          throw std::invalid_argument("plate buoyancy needs a positive slab for every particle (particle " +
                                      std::to_string(i) + ")");
    upload_bonds(s);
  }

  int size() const { return n_; }
  int bonds() const { return nbonds_; }

  // `bond_pairs`: s.bonds must hold the pairs (restore() checks the states alone).
  void check_sizes(const HostState& s, bool bond_pairs = true) const {
    bool ok = static_cast<int>(s.size()) == n_ &&
              (bond_pairs ? s.bond_state.size() == s.bonds.size() : s.bond_state.size() == std::size_t(nbonds_));
#define ICEDEM_SIZE_OK(name, T, init, use, rw, doc) ok = ok && s.name.size() == s.x.size();
    ICEDEM_PARTICLE_FIELDS(ICEDEM_SIZE_OK)
#undef ICEDEM_SIZE_OK
    if (!ok) throw std::invalid_argument("HostState arrays have inconsistent sizes");
  }

  // Every HostState array and the bond states, as they are on the device.
  void download(HostState& s) {
    check_sizes(s);
    download_all(s);
  }
  // The particle and bond state of a snapshot, the bond pairs (a run's may differ from its
  // scene's: a keel that froze where it settled) and the positions at the last list build;
  // restore() puts the states back (the pairs are the constructor's).
  void save(StepperSnapshot& c) {
    c.state.resize(n_);
    download_all(c.state);
    x_ref_.download(c.x_ref);
    BondColumns b;
    bi_.download(b.i);
    bj_.download(b.j);
    rest_.download(b.rest);
    strength_.download(b.strength);
    c.state.bonds = b.pairs();
  }
  void restore(const StepperSnapshot& c) {
    if (c.x_ref.size() != static_cast<std::size_t>(n_))
      throw std::invalid_argument("checkpoint does not match this scene (particle counts differ)");
    check_sizes(c.state, false);
#define ICEDEM_UPLOAD(name, T, init, use, rw, doc) name##_.upload(c.state.name);
    ICEDEM_PARTICLE_FIELDS(ICEDEM_UPLOAD)
#undef ICEDEM_UPLOAD
    upload_force_flags(c.state);
    upload_bond_states(c.state.bond_state);
    x_ref_.upload(c.x_ref);
  }

  std::size_t broken_bonds() {
    std::vector<physics::BondState> b;
    download_bond_states(b);
    std::size_t n = 0;
    for (const auto& x : b) n += x.status == physics::kBondBroken;
    return n;
  }

  kernels::ParticleView view() {
    kernels::ParticleView v;
#define ICEDEM_VIEW(name, T, init, use, rw, doc) v.name = name##_.data();
    ICEDEM_PARTICLE_FIELDS(ICEDEM_VIEW)
#undef ICEDEM_VIEW
    v.x_ref = x_ref_.data();
    v.x_next = fused_ ? x_next_.data() : nullptr;
    v.v_next = fused_ ? v_next_.data() : nullptr;
    v.w_next = fused_ ? w_next_.data() : nullptr;
    v.crush_next = fused_ ? crush_next_.data() : nullptr;
    v.n = n_;
    return v;
  }
  // Whether the force pass may take the next kick and drift (physics::SimParams::fused_kick,
  // with recomputed shares).
  bool fuses_kick() const { return fused_; }
  // After a force pass that took the kick: the x, v, w and crushed depth it wrote are current.
  void kinematics_computed() {
    std::swap(x_, x_next_);
    std::swap(v_, v_next_);
    std::swap(w_, w_next_);
    std::swap(crush_, crush_next_);
  }
  // The bonds as they stand (the current state buffer), for every kernel but the force pass.
  kernels::BondView bond_view() { return bond_view_for(cur_); }
  // The force pass's view: it reads the current state and writes the next one (the same
  // buffer with gathered shares, the other one with recomputed shares).
  kernels::BondView force_pass_view() { return bond_view_for(recompute_ ? 1 - cur_ : cur_); }
  // After a force pass that computed the bonds: the state it wrote is current.
  void bonds_computed() {
    if (recompute_) cur_ = 1 - cur_;
  }
  bool recomputes_shares() const { return recompute_; }

  std::size_t device_bytes() const {
    std::size_t b = 0;
#define ICEDEM_BYTES(name, T, init, use, rw, doc) b += name##_.bytes();
    ICEDEM_PARTICLE_FIELDS(ICEDEM_BYTES)
#undef ICEDEM_BYTES
    auto add = [&b](const auto&... bufs) { ((b += bufs.bytes()), ...); };
    add(x_ref_, bi_, bj_, own_start_, in_start_, in_bond_, rest_, strength_, bstate_[0], bstate_[1], bstatus_[0],
        bstatus_[1], partner_, x_next_, v_next_, w_next_, crush_next_);
    return b;
  }

 private:
  kernels::BondView bond_view_for(int out) {
    return {bi_.data(),
            bj_.data(),
            rest_.data(),
            strength_.data(),
            bstate_[cur_].data(),
            bstatus_[cur_].data(),
            bstate_[out].data(),
            bstatus_[out].data(),
            partner_.data(),
            own_start_.data(),
            in_start_.data(),
            in_bond_.data(),
            nbonds_,
            recompute_ ? 1 : 0};
  }
  // The flags with the bits of the forces that act on a particle (physics::force_flags).
  void upload_force_flags(const HostState& s) {
    std::vector<std::uint8_t> f(s.flags.size());
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = physics::force_flags(s.flags[i], s.edge_normal[i], s.f_ext[i]);
    flags_.upload(f);
  }
  // Bonds: sorted by i (HostState::finalize_bonds), so the bonds each particle owns are a
  // contiguous range; the bonds where it is j are listed in CSR rows, built once.
  void upload_bonds(const HostState& s) {
    const int nb = static_cast<int>(s.bonds.size());
    std::vector<int> bi(nb), bj(nb), own(n_ + 1, 0), in(n_ + 1, 0);
    std::vector<double> rest(nb);
    std::vector<float> strength(nb);
    for (int k = 0; k < nb; ++k) {
      bi[k] = s.bonds[k].i;
      bj[k] = s.bonds[k].j;
      rest[k] = s.bonds[k].rest;
      strength[k] = s.bonds[k].strength;
      if (!(strength[k] > 0.f && strength[k] <= 1.f))
        throw std::invalid_argument("bond strength share must be in (0, 1]");
      if (bi[k] < 0 || bj[k] >= n_ || bi[k] >= bj[k] || (k && bi[k] < bi[k - 1]))
        throw std::invalid_argument("bonds must have 0 <= i < j < n, sorted by i");
      ++own[bi[k] + 1];
      ++in[bj[k] + 1];
    }
    for (int i = 0; i < n_; ++i) {
      own[i + 1] += own[i];
      in[i + 1] += in[i];
    }
    std::vector<int> in_bond(nb);
    std::vector<int> cur(in.begin(), in.end() - 1);
    for (int k = 0; k < nb; ++k) in_bond[cur[bj[k]]++] = k;
    bi_.upload(bi);
    bj_.upload(bj);
    rest_.upload(rest);
    strength_.upload(strength);
    upload_bond_states(s.bond_state);
    if (!recompute_) partner_.resize(static_cast<std::size_t>(fields::kPartnerFloats) * nb);
    own_start_.upload(own);
    in_start_.upload(in);
    in_bond_.upload(in_bond);
    nbonds_ = nb;
  }
  void download_all(HostState& s) {
    exec_.sync();
#define ICEDEM_DOWNLOAD(name, T, init, use, rw, doc) name##_.download(s.name);
    ICEDEM_PARTICLE_FIELDS(ICEDEM_DOWNLOAD)
#undef ICEDEM_DOWNLOAD
    download_bond_states(s.bond_state);
  }
  // Bond states travel as HostState's records and live on the device field by field.
  void upload_bond_states(const std::vector<physics::BondState>& b) {
    const std::size_t nb = b.size();
    std::vector<float> f(fields::kBondStateFloats * nb);
    std::vector<unsigned char> st(nb);
    for (std::size_t k = 0; k < nb; ++k) {
      std::size_t c = 0;
#define ICEDEM_PUT(member) f[(c++) * nb + k] = b[k].member;
      ICEDEM_BOND_STATE_FLOATS(ICEDEM_PUT)
#undef ICEDEM_PUT
      st[k] = b[k].status;
    }
    bstate_[cur_].upload(f);
    bstatus_[cur_].upload(st);
    if (recompute_) {  // the force pass writes every bond's next state
      bstate_[1 - cur_].resize(f.size());
      bstatus_[1 - cur_].resize(st.size());
    }
  }
  void download_bond_states(std::vector<physics::BondState>& b) {
    std::vector<float> f;
    std::vector<unsigned char> st;
    bstate_[cur_].download(f);
    bstatus_[cur_].download(st);
    const std::size_t nb = st.size();
    b.resize(nb);
    for (std::size_t k = 0; k < nb; ++k) {
      std::size_t c = 0;
#define ICEDEM_GET(member) b[k].member = f[(c++) * nb + k];
      ICEDEM_BOND_STATE_FLOATS(ICEDEM_GET)
#undef ICEDEM_GET
      b[k].status = st[k];
    }
  }

  Exec& exec_;
  int n_;
  bool recompute_;  // physics::kSharesRecomputed
  bool fused_;      // physics::SimParams::fused_kick, with recomputed shares
  int cur_ = 0;     // the bond state buffer that holds the current states
  int nbonds_ = 0;
#define ICEDEM_BUFFER(name, T, init, use, rw, doc) Buf<T> name##_;
  ICEDEM_PARTICLE_FIELDS(ICEDEM_BUFFER)
#undef ICEDEM_BUFFER
  Buf<physics::Vec3f> x_ref_;
  Buf<physics::Vec3> x_next_, v_next_, w_next_;  // the fused kick's (fused_ only)
  Buf<float> crush_next_;
  Buf<int> bi_, bj_, own_start_, in_start_, in_bond_;
  Buf<double> rest_;
  Buf<float> strength_;   // BondPair::strength
  Buf<float> bstate_[2];  // kBondStateFloats x bonds (BondView); the second only with recomputed shares
  Buf<unsigned char> bstatus_[2];
  Buf<float> partner_;  // kPartnerFloats x bonds; only with gathered shares
};

}  // namespace icedem::units
