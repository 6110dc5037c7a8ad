#pragma once
// The step loop and the paper's neighbour-list algorithm, written once against an
// execution policy `Exec` (cpu::Exec or cuda::Exec) that supplies buffers, for_each,
// a stable key-value sort and an inclusive scan. Included by exactly one .cpp (cpu) and
// one .cu (cuda) that instantiate it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <sstream>
#include <utility>
#include <vector>

#include "sim/backend/step_kernels.h"
#include "sim/backend/stepper.h"

namespace icedem {

template <class Exec>
class StepperCore final : public Stepper {
  template <class T>
  using Buf = typename Exec::template Buffer<T>;

 public:
  StepperCore(const HostState& s, const physics::SimParams& p, const StepperOptions& o)
      : p_(p), n_(static_cast<int>(s.size())), sample_every_(o.sample_every) {
    if (n_ == 0) throw std::invalid_argument("no particles to simulate");
    if (p_.max_neighbors < 1) throw std::invalid_argument("max_neighbors must be positive");
    check_sizes(s);
    const int nb = static_cast<int>(s.bonds.size());
    x_.upload(s.x);
    v_.upload(s.v);
    w_.upload(s.w);
    q_.upload(s.q);
    fext_.upload(s.f_ext);
    flags_.upload(s.flags);
    slab_lo_.upload(s.slab_lo);
    slab_hi_.upload(s.slab_hi);
    anchor_.upload(s.anchor);
    edge_normal_.upload(s.edge_normal);
    if (p_.water.enabled && p_.water.model == physics::kBuoyancyPlate)
      for (int i = 0; i < n_; ++i)
        if (!(s.slab_lo[i] + s.slab_hi[i] > 0.f))
          throw std::invalid_argument("plate buoyancy needs a positive slab for every particle (particle " +
                                      std::to_string(i) + ")");
    setup_structure(o.structure);
    xref_.resize(n_);
    f_.resize(n_);
    t_.resize(n_);
    f_.zero();
    t_.zero();

    // Bonds: sorted by i (HostState::finalize_bonds), so the bonds each particle owns are
    // a contiguous range; the bonds where it is j are listed in CSR rows, built once.
    std::vector<int> bi(nb), bj(nb), own(n_ + 1, 0), in(n_ + 1, 0);
    std::vector<double> rest(nb);
    for (int k = 0; k < nb; ++k) {
      bi[k] = s.bonds[k].i;
      bj[k] = s.bonds[k].j;
      rest[k] = s.bonds[k].rest;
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
    upload_bond_states(s.bond_state);
    partner_.resize(static_cast<std::size_t>(kernels::kPartnerFields) * nb);
    own_start_.upload(own);
    in_start_.upload(in);
    in_bond_.upload(in_bond);
    nbonds_ = nb;

    const std::size_t cells = static_cast<std::size_t>(p_.grid.nx) * p_.grid.ny * p_.grid.nz;
    key_.resize(n_);
    key_sorted_.resize(n_);
    id_.resize(n_);
    id_sorted_.resize(n_);
    cell_start_.resize(cells);
    cell_end_.resize(cells);
    n_jgi_.resize(n_);
    for (int b = 0; b < 2; ++b) {
      s_jgi_[b].resize(n_ + 1);
      s_jgi_[b].zero();
    }
    rev_count_.resize(n_);
    rev_start_.resize(n_ + 1);
    rev_start_.zero();
    cursor_.resize(n_);
    status_.resize(1);
    status_.zero();
    reset_status();

    if (o.resume) {
      restore(*o.resume);
    } else {
      build_neighbors(true);
      check_build();
      compute_forces(false);
    }
  }

  void pack_render(const RenderPack& r) override {
    if (r.mode == 1) label_floes();
    const int m = std::max(n_, nbonds_);
    exec_.for_each(m, kernels::PackRender{pview(), bview(), r.pos_radius, r.key, r.bond_state, floe_.data(), r.origin,
                                          p_.particle.radius, p_.bond.soft_ratio, p_.water.level, r.mode, r.frame});
  }

  std::vector<int> floe_labels() override {
    label_floes();
    std::vector<int> out;
    floe_.download(out);
    return out;
  }

  // Label propagation on the device: hook along unbroken bonds, then jump to roots, until a
  // sweep changes nothing (the flag is read every 4 sweeps, only when floes are asked for).
  void label_floes() {
    floe_.resize(n_);
    floe_changed_.resize(1);
    exec_.for_each(n_, kernels::FloeInit{floe_.data()});
    for (int sweep = 0; sweep < 100000; ++sweep) {
      if (sweep % 4 == 0) floe_changed_.zero();
      if (nbonds_) exec_.for_each(nbonds_, kernels::FloeHook{bview(), floe_.data(), floe_changed_.data()});
      exec_.for_each(n_, kernels::FloeJump{floe_.data()});
      exec_.for_each(n_, kernels::FloeJump{floe_.data()});
      if (sweep % 4 == 3) {
        std::vector<int> c;
        floe_changed_.download(c);
        if (!c[0]) return;
      }
    }
    throw std::runtime_error("floe labelling did not converge");
  }

  void pack_render_host(std::vector<float>& pos, std::vector<float>& key, std::vector<float>& bonds,
                        physics::Vec3 origin, int mode, float frame) override {
    pos.resize(4 * static_cast<std::size_t>(n_));
    key.resize(n_);
    if (bonds.size() != static_cast<std::size_t>(nbonds_)) bonds.assign(nbonds_, 0.f);
    if (render_pos_.size() != pos.size()) {
      render_pos_.resize(pos.size());
      render_key_.resize(key.size());
      render_bonds_.resize(std::max(nbonds_, 1));
    }
    render_bonds_.upload(bonds.empty() ? nullptr : bonds.data(), bonds.size());
    pack_render({render_pos_.data(), render_key_.data(), render_bonds_.data(), origin, mode, frame});
    render_pos_.download(pos);
    render_key_.download(key);
    if (nbonds_) render_bonds_.download(bonds);
  }

  StepperSnapshot snapshot() override {
    if (slot_ > 0) throw std::logic_error("take the load samples before a snapshot");
    StepperSnapshot c;
    c.state.resize(n_);
    download_raw(c.state);
    c.kick_pending = kick_pending_ ? 1 : 0;
    fext_.download(c.state.f_ext);
    flags_.download(c.state.flags);
    slab_lo_.download(c.state.slab_lo);
    slab_hi_.download(c.state.slab_hi);
    anchor_.download(c.state.anchor);
    edge_normal_.download(c.state.edge_normal);
    xref_.download(c.x_ref);
    leg_offset_.download(c.leg_offset);
    leg_velocity_.download(c.leg_velocity);
    s_jgi_[cur_].download(c.s_jgi);
    const std::size_t used = static_cast<std::size_t>(c.s_jgi[n_]);
    l_p_.download(c.l_p);
    l_n_[cur_].download(c.l_n);
    rev_start_.download(c.rev_start);
    rev_slot_.download(c.rev_slot);
    spring_[sp_cur_].download(c.spring);
    for (auto* v : {&c.l_p, &c.l_n, &c.rev_slot}) v->resize(used);
    c.spring.resize(used);
    c.steps = counters_.steps;
    c.rebuilds = counters_.rebuilds;
    c.check_step = check_step_;
    c.check_pending = check_pending_ ? 1 : 0;
    if (check_pending_) {
      exec_.wait_copy(&status_host_);
      exec_.post_copy(status_.data(), sizeof(kernels::StepStatus));  // keep the copy pending
    }
    const kernels::StepStatus st = status_host_;
    c.status[0] = st.rebuild;
    c.status[1] = st.error;
    c.status[2] = st.error_particle;
    c.status[3] = st.max_count;
    c.status[4] = st.list_total;
    c.drive = p_.step.drive_velocity;
    c.current = p_.water.current;
    return c;
  }

  void step(int nsteps) override {
    for (int s = 0; s < nsteps; ++s) {
      kick_drift();
      ++counters_.steps;
      if (counters_.steps % kCheckInterval == 0) {
        // Act on the check launched kCheckInterval steps ago (the device is ahead of the
        // host by at most that much), then launch the next one.
        if (check_pending_) act_on_status();
        exec_.for_each(n_, kernels::CheckStatus{pview(), status_.data(), 0.5 * p_.step.skin,
                                                2.0 * kCheckInterval * p_.step.dt, p_.step.vmax_abort});
        exec_.post_copy(status_.data(), sizeof(kernels::StepStatus));
        check_pending_ = true;
        check_step_ = counters_.steps;
      }
      compute_forces(true);
    }
  }

  void finish() override { exec_.sync(); }

  // The state at the end of the last step: the pending second half kick is applied to the
  // copy, as the next KickDrift will apply it on the device.
  void download(HostState& s) override {
    download_raw(s);
    if (!kick_pending_) return;
    const physics::Vec3 drive = drive_now();
    for (int i = 0; i < n_; ++i)
      kernels::half_kick(s.flags[i], s.v[i], s.w[i], s.force[i], s.torque[i], h_m(), h_i(), drive);
  }

  void download_raw(HostState& s) {
    check_sizes(s);
    exec_.sync();
    flags_.download(s.flags);
    x_.download(s.x);
    v_.download(s.v);
    w_.download(s.w);
    q_.download(s.q);
    f_.download(s.force);
    t_.download(s.torque);
    download_bond_states(s.bond_state);
  }

  std::vector<std::pair<int, int>> neighbor_pairs() override {
    exec_.sync();
    std::vector<int> s, lp, ln;
    s_jgi_[cur_].download(s);
    l_p_.download(lp);
    l_n_[cur_].download(ln);
    std::vector<std::pair<int, int>> out;
    out.reserve(s[n_]);
    for (int k = 0; k < s[n_]; ++k) out.emplace_back(lp[k], ln[k]);
    return out;
  }

  std::vector<LoadSample> take_load_samples() override {
    flush_samples();
    std::vector<LoadSample> out;
    out.swap(host_samples_);
    return out;
  }
  void set_drive_velocity(physics::Vec3 v) override { p_.step.drive_velocity = v; }
  // The drive velocity now: ramped linearly from zero over drive_ramp seconds.
  physics::Vec3 drive_now() const {
    const double r = p_.step.drive_ramp > 0 ? std::min(1.0, time() / p_.step.drive_ramp) : 1.0;
    return r * p_.step.drive_velocity;
  }
  void set_current(physics::Vec3 u) override { p_.water.current = u; }
  double time() const override { return static_cast<double>(counters_.steps) * p_.step.dt; }
  std::size_t broken_bonds() override {
    std::vector<physics::BondState> b;
    download_bond_states(b);
    std::size_t n = 0;
    for (const auto& x : b) n += x.status == physics::kBondBroken;
    return n;
  }

  const physics::SimParams& params() const override { return p_; }
  StepperCounters counters() const override { return counters_; }
  std::string device_name() const override { return exec_.device_name(); }
  Backend backend() const override { return Exec::kBackend; }
  std::size_t device_bytes() const override {
    std::size_t b = 0;
    auto add = [&b](const auto&... bufs) { ((b += bufs.bytes()), ...); };
    add(x_, v_, w_, xref_, f_, t_, fext_, q_, flags_, bi_, bj_, own_start_, in_start_, in_bond_, rest_, bstate_, bstatus_, partner_,
        key_, key_sorted_, id_, id_sorted_, cell_start_, cell_end_, n_jgi_, l_p_, s_jgi_[0], s_jgi_[1],
        l_n_[0], l_n_[1], spring_[0], spring_[1], rev_count_, rev_start_, rev_slot_, cursor_, status_,
        slab_lo_, slab_hi_, anchor_, edge_normal_, members_, bucket_start_, bucket_members_, leg_offset_,
        leg_velocity_, leg_dyn_, loads_, sums_, samples_);
    return b + exec_.scratch_bytes();
  }

  JamStats jam_stats(const std::vector<std::pair<double, double>>& zone, double reach) override {
    if (zone.size() > static_cast<std::size_t>(kernels::kMaxLegs))
      throw std::invalid_argument("jam zone: at most 8 corners");
    kernels::JamZone z{};
    z.vertices = static_cast<int>(zone.size());
    for (std::size_t k = 0; k < zone.size(); ++k) {
      z.x[k] = zone[k].first;
      z.y[k] = zone[k].second;
    }
    z.reach = reach;
    label_floes();
    floe_legs_.resize(n_);
    floe_size_.resize(n_);
    jam_counters_.resize(kernels::kJamCounters);
    floe_legs_.zero();
    floe_size_.zero();
    jam_counters_.zero();
    exec_.for_each(n_, kernels::JamMark{pview(), bview(), sview(false), z, p_.particle.radius, floe_.data(),
                                        floe_legs_.data(), floe_size_.data(), jam_counters_.data()});
    exec_.for_each(n_, kernels::JamFloes{floe_.data(), floe_legs_.data(), floe_size_.data(), jam_counters_.data()});
    std::vector<int> c;
    jam_counters_.download(c);
    JamStats js;
    js.time = time();
    js.floes_on_legs = c[0];
    js.jam_particles = c[1];
    js.largest_jam = c[2];
    js.zone_particles = c[3];
    js.zone_broken = c[4];
    return js;
  }

  ListStats list_stats() const override {
    return {nbonds_, list_total_, capacity_, counters_.rebuilds, counters_.steps};
  }

  // Times each part of the step on the current state (the state moves on while timing):
  // the parts of the fused particle step by difference, switching one part off at a time.
  PhaseTimes profile(int steps) override {
    PhaseTimes pt;
    auto per_step = [&](auto&& body) {
      body();  // warm
      return exec_.time_ms([&] {
               for (int s = 0; s < steps; ++s) body();
             }) / steps;
    };
    pt.kick_drift_ms = per_step([&] { kick_drift(); });
    auto part = [&](int parts) { return per_step([&] { particle_step(p_.step.dt, false, parts); }); };
    pt.particle_step_ms = part(kernels::kPartAll);
    pt.bonds_ms = pt.particle_step_ms - part(kernels::kPartAll & ~kernels::kPartBonds);
    pt.contacts_ms = pt.particle_step_ms - part(kernels::kPartAll & ~kernels::kPartContacts);
    pt.structure_ms = pt.particle_step_ms - part(kernels::kPartAll & ~kernels::kPartStructure);
    pt.water_kick_ms = part(0);
    pt.neighbor_build_ms = exec_.time_ms([&] { build_neighbors(false); });
    pt.check_ms = per_step([&] {
      exec_.for_each(n_, kernels::CheckStatus{pview(), status_.data(), 0.5 * p_.step.skin,
                                              2.0 * kCheckInterval * p_.step.dt, p_.step.vmax_abort});
    });
    render_pos_.resize(4 * static_cast<std::size_t>(n_));
    render_key_.resize(n_);
    render_bonds_.resize(std::max(nbonds_, 1));
    pt.render_pack_ms = per_step([&] {
      pack_render({render_pos_.data(), render_key_.data(), render_bonds_.data(), {0, 0, 0}, 0, 0.f});
    });
    reset_status();
    return pt;
  }

 private:
  static constexpr int kCheckInterval = 10;
  static constexpr int kSampleSlots = 4096;

  void check_sizes(const HostState& s) const {
    if (static_cast<int>(s.size()) != n_ || s.v.size() != s.x.size() || s.w.size() != s.x.size() ||
        s.q.size() != s.x.size() || s.f_ext.size() != s.x.size() || s.flags.size() != s.x.size() ||
        s.slab_lo.size() != s.x.size() || s.slab_hi.size() != s.x.size() || s.anchor.size() != s.x.size() ||
        s.edge_normal.size() != s.x.size() ||
        s.bond_state.size() != s.bonds.size())
      throw std::invalid_argument("HostState arrays have inconsistent sizes");
  }

  kernels::ParticleView pview() {
    return {x_.data(),       v_.data(),      w_.data(),      f_.data(),      t_.data(),
            xref_.data(),    fext_.data(),   q_.data(),      flags_.data(),  slab_lo_.data(),
            slab_hi_.data(), anchor_.data(), edge_normal_.data(), n_};
  }
  kernels::StructureView sview(bool record) {
    return {members_.data(), bucket_start_.data(), bucket_members_.data(), bucket_grid_,
            leg_offset_.data(), leg_velocity_.data(), loads_.data(), reference_, n_members_,
            n_legs_, record ? 1 : 0};
  }

  // Buckets the members on a uniform grid over their bounding boxes, inflated by the
  // particle radius and the search margin (room for compliant motion).
  void setup_structure(const Structure& st) {
    n_members_ = static_cast<int>(st.members.size());
    n_legs_ = static_cast<int>(st.legs.size());
    reference_ = st.reference;
    p_.structure.friction = st.friction;
    margin_ = st.search_margin;
    if (n_legs_ > kernels::kMaxLegs) throw std::invalid_argument("too many legs");
    if (n_members_ == 0) {
      bucket_start_.resize(1);
      bucket_start_.zero();
      return;
    }
    const double pad = p_.particle.radius + margin_;
    physics::Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    auto box = [&](const physics::Member& m, physics::Vec3& a, physics::Vec3& b) {
      const double r = std::max(m.r0, m.r1) + pad;
      a = {std::min(m.a.x, m.b.x) - r, std::min(m.a.y, m.b.y) - r, std::min(m.a.z, m.b.z) - r};
      b = {std::max(m.a.x, m.b.x) + r, std::max(m.a.y, m.b.y) + r, std::max(m.a.z, m.b.z) + r};
    };
    for (const auto& m : st.members) {
      if (m.leg < 0 || m.leg >= n_legs_) throw std::invalid_argument("member refers to a missing leg");
      physics::Vec3 a, b;
      box(m, a, b);
      lo = {std::min(lo.x, a.x), std::min(lo.y, a.y), std::min(lo.z, a.z)};
      hi = {std::max(hi.x, b.x), std::max(hi.y, b.y), std::max(hi.z, b.z)};
    }
    double cell = std::max(1.0, 4.0 * p_.particle.radius);
    auto dims = [&](double c) {
      return std::array<long long, 3>{static_cast<long long>((hi.x - lo.x) / c) + 1,
                                      static_cast<long long>((hi.y - lo.y) / c) + 1,
                                      static_cast<long long>((hi.z - lo.z) / c) + 1};
    };
    while (dims(cell)[0] * dims(cell)[1] * dims(cell)[2] > 4000000) cell *= 1.5;
    const auto d = dims(cell);
    bucket_grid_ = {lo, cell, static_cast<int>(d[0]), static_cast<int>(d[1]), static_cast<int>(d[2])};
    const std::size_t nb = static_cast<std::size_t>(d[0] * d[1] * d[2]);
    std::vector<std::vector<int>> lists(nb);
    for (int k = 0; k < n_members_; ++k) {
      physics::Vec3 a, b;
      box(st.members[k], a, b);
      const int x0 = static_cast<int>((a.x - lo.x) / cell), x1 = static_cast<int>((b.x - lo.x) / cell);
      const int y0 = static_cast<int>((a.y - lo.y) / cell), y1 = static_cast<int>((b.y - lo.y) / cell);
      const int z0 = static_cast<int>((a.z - lo.z) / cell), z1 = static_cast<int>((b.z - lo.z) / cell);
      for (int z = z0; z <= std::min(z1, bucket_grid_.nz - 1); ++z)
        for (int y = y0; y <= std::min(y1, bucket_grid_.ny - 1); ++y)
          for (int x = x0; x <= std::min(x1, bucket_grid_.nx - 1); ++x)
            lists[physics::cell_index(bucket_grid_, x, y, z)].push_back(k);
    }
    std::vector<int> start(nb + 1, 0), ids;
    for (std::size_t b = 0; b < nb; ++b) {
      start[b + 1] = start[b] + static_cast<int>(lists[b].size());
      ids.insert(ids.end(), lists[b].begin(), lists[b].end());
    }
    members_.upload(st.members);
    bucket_start_.upload(start);
    bucket_members_.upload(ids);
    std::vector<kernels::LegDynamics> dyn;
    bool any_compliant = false;
    for (const auto& leg : st.legs) {
      const auto& c = leg.compliant;
      physics::Vec3 dir = c.direction;
      const double dn = physics::norm(dir);
      if (c.enabled && !(dn > 0)) throw std::invalid_argument("compliant leg: direction must be non-zero");
      if (dn > 0) dir = (1.0 / dn) * dir;
      const double damping = 2.0 * c.damping_ratio * std::sqrt(c.stiffness * c.mass);
      dyn.push_back({c.mass, c.stiffness, damping, dir, c.enabled ? 1 : 0});
      any_compliant = any_compliant || c.enabled;
    }
    compliant_ = any_compliant;
    leg_dyn_.upload(dyn);
    leg_offset_.resize(n_legs_);
    leg_velocity_.resize(n_legs_);
    leg_offset_.zero();
    leg_velocity_.zero();
    loads_.resize(static_cast<std::size_t>(n_legs_) * 6 * n_);
    loads_.zero();
    sums_.resize(static_cast<std::size_t>(n_legs_) * 6);
    sums_.zero();
    samples_.resize(static_cast<std::size_t>(kSampleSlots) * n_legs_ * 9);
    // Contact stiffness of a sphere on rigid steel: that of two ice spheres; damping for the
    // same restitution with the sphere's own mass.
    p_.structure.kn = p_.contact.kn;
    const double zeta_n = p_.contact.damp_n / (2.0 * std::sqrt(p_.contact.kn * 0.5 * p_.particle.mass));
    p_.structure.damp_n = 2.0 * zeta_n * std::sqrt(p_.structure.kn * p_.particle.mass);
    p_.structure.damp_t = p_.structure.damp_n;
  }

  void flush_samples() {
    if (slot_ == 0) return;
    std::vector<double> raw;
    exec_.sync();
    samples_.download(raw);
    for (int k = 0; k < slot_; ++k) {
      LoadSample ls{slot_time_[k], {}};
      for (int l = 0; l < n_legs_; ++l) {
        const double* o = raw.data() + (static_cast<std::size_t>(k) * n_legs_ + l) * 9;
        ls.legs.push_back({{o[0], o[1], o[2]}, {o[3], o[4], o[5]}, {o[6], o[7], o[8]}});
      }
      host_samples_.push_back(std::move(ls));
    }
    slot_ = 0;
    slot_time_.clear();
  }
  // Bond states travel as HostState's records and live on the device field by field.
  void upload_bond_states(const std::vector<physics::BondState>& b) {
    const std::size_t nb = b.size();
    std::vector<float> f(kernels::kStateFields * nb);
    std::vector<unsigned char> st(nb);
    for (std::size_t k = 0; k < nb; ++k) {
      const physics::BondState& s = b[k];
      const float v[kernels::kStateFields] = {s.shear.x, s.shear.y, s.shear.z, s.bend.x,  s.bend.y,
                                              s.bend.z,  s.twist,   s.rn_max,  s.rs_max};
      for (int c = 0; c < kernels::kStateFields; ++c) f[c * nb + k] = v[c];
      st[k] = s.status;
    }
    bstate_.upload(f);
    bstatus_.upload(st);
  }
  void download_bond_states(std::vector<physics::BondState>& b) {
    std::vector<float> f;
    std::vector<unsigned char> st;
    bstate_.download(f);
    bstatus_.download(st);
    const std::size_t nb = st.size();
    b.resize(nb);
    for (std::size_t k = 0; k < nb; ++k) {
      auto v = [&](int c) { return f[c * nb + k]; };
      b[k] = physics::BondState{{v(0), v(1), v(2)}, {v(3), v(4), v(5)}, v(6), v(7), v(8), st[k]};
    }
  }

  kernels::BondView bview() {
    return {bi_.data(),        bj_.data(),        rest_.data(),     bstate_.data(), bstatus_.data(),
            partner_.data(),   own_start_.data(), in_start_.data(), in_bond_.data(), nbonds_};
  }
  kernels::NeighborView nview() {
    return {key_.data(),        id_.data(),          cell_start_.data(),         cell_end_.data(),
            n_jgi_.data(),      s_jgi_[cur_].data(), l_p_.data(),                l_n_[cur_].data(),
            spring_[sp_cur_].data(), spring_[sp_cur_ ^ 1].data(), rev_count_.data(), rev_start_.data(),
            rev_slot_.data(),   p_.max_neighbors,    static_cast<int>(capacity_)};
  }

  void restore(const StepperSnapshot& c) {
    if (c.x_ref.size() != static_cast<std::size_t>(n_) || c.s_jgi.size() != static_cast<std::size_t>(n_) + 1 ||
        c.rev_start.size() != static_cast<std::size_t>(n_) + 1 || c.leg_offset.size() != static_cast<std::size_t>(n_legs_))
      throw std::invalid_argument("checkpoint does not match this scene (particle or leg counts differ)");
    const std::size_t used = static_cast<std::size_t>(c.s_jgi[n_]);
    if (c.l_p.size() != used || c.l_n.size() != used || c.rev_slot.size() != used || c.spring.size() != used)
      throw std::invalid_argument("checkpoint's neighbour list is inconsistent");
    xref_.upload(c.x_ref);
    f_.upload(c.state.force);
    t_.upload(c.state.torque);
    s_jgi_[cur_].upload(c.s_jgi);
    rev_start_.upload(c.rev_start);
    list_total_ = static_cast<int>(used);
    reserve_list(std::max<std::size_t>(2 * used, n_));
    l_p_.upload_into(c.l_p);
    l_n_[cur_].upload_into(c.l_n);
    rev_slot_.upload_into(c.rev_slot);
    spring_[sp_cur_].upload_into(c.spring);
    if (n_legs_ > 0) {
      leg_offset_.upload(c.leg_offset);
      leg_velocity_.upload(c.leg_velocity);
    }
    counters_.steps = c.steps;
    counters_.rebuilds = c.rebuilds;
    kick_pending_ = c.kick_pending != 0;
    check_step_ = c.check_step;
    check_pending_ = c.check_pending != 0;
    kernels::StepStatus st{c.status[0], c.status[1], c.status[2], c.status[3], c.status[4]};
    status_.upload(&st, 1);
    if (check_pending_) exec_.post_copy(status_.data(), sizeof(kernels::StepStatus));
    p_.step.drive_velocity = c.drive;
    p_.water.current = c.current;
  }

  // Slot storage of the list for `cap` slots. The spring buffer being read keeps its size
  // and contents until the next build has carried its histories over.
  void reserve_list(std::size_t cap) {
    if (cap <= capacity_) return;
    capacity_ = cap;
    l_p_.resize(cap);
    l_n_[cur_].resize(cap);
    rev_slot_.resize(cap);
    spring_[sp_cur_].resize(cap);
    spring_[sp_cur_ ^ 1].resize(cap);
  }

  void reset_status() { exec_.for_each(1, kernels::ResetStatus{status_.data()}); }

  void kick_drift() {
    exec_.for_each(n_, kernels::KickDrift{pview(), drive_now(), p_.step.dt, h_m(), h_i(), kick_pending_ ? 1 : 0});
    kick_pending_ = false;
  }

  // The fused particle step and the gather of the bond shares computed by their owners;
  // then the freshly written contact springs are current.
  void particle_step(double dt, bool record, int parts) {
    exec_.for_each(n_, kernels::ParticleStep{pview(), bview(), nview(), sview(record), p_.bond, p_.contact,
                                             p_.structure, p_.water, p_.step.gravity, p_.particle.mass,
                                             p_.particle.inertia, p_.particle.radius, p_.step.damp_lin,
                                             p_.step.damp_rot, p_.step.edge_stiffness, p_.step.edge_damping, dt,
                                             parts});
    if ((parts & kernels::kPartBonds) && nbonds_) exec_.for_each(n_, kernels::BondGather{pview(), bview()});
    sp_cur_ ^= 1;
    kick_pending_ = dt > 0;
  }
  double h_m() const { return 0.5 * p_.step.dt / p_.particle.mass; }
  double h_i() const { return 0.5 * p_.step.dt / p_.particle.inertia; }

  // kick = false at set-up: forces of the initial state, no history increments, no kick.
  void compute_forces(bool kick) {
    const double dt = kick ? p_.step.dt : 0.0;
    const bool store = kick && sample_every_ > 0 && counters_.steps % sample_every_ == 0;
    const bool record = n_legs_ > 0 && kick && (store || compliant_);
    particle_step(dt, record, kernels::kPartAll);
    if (record) {
      exec_.segmented_sum(loads_.data(), sums_.data(), n_legs_ * 6, n_);
      if (store && slot_ == kSampleSlots) flush_samples();
      exec_.for_each(1, kernels::LegUpdate{sums_.data(), samples_.data(), leg_offset_.data(),
                                           leg_velocity_.data(), leg_dyn_.data(), n_legs_, slot_,
                                           store ? 1 : 0, p_.step.dt});
      if (store) {
        slot_time_.push_back(time());
        ++slot_;
      }
    }
  }

  void act_on_status() {
    exec_.wait_copy(&status_host_);
    check_pending_ = false;
    const kernels::StepStatus st = status_host_;
    if (st.error) raise(st, check_step_);
    list_total_ = st.list_total;
    // Keep the slots at least twice those used, so that the next build (launched before
    // the host sees its count) fits.
    if (2 * static_cast<std::size_t>(st.list_total) > capacity_) grow_to_ = 4 * static_cast<std::size_t>(st.list_total);
    if (st.rebuild) {
      reset_status();
      build_neighbors(false);
    }
  }

  void check_build() {
    exec_.post_copy(status_.data(), sizeof(kernels::StepStatus));
    exec_.wait_copy(&status_host_);
    if (status_host_.error) raise(status_host_, counters_.steps);
  }

  [[noreturn]] void raise(const kernels::StepStatus& st, long long step) {
    std::ostringstream m;
    const int i = st.error_particle;
    std::vector<physics::Vec3> x, v;
    x_.download(x);
    v_.download(v);
    m << "step " << step << ": particle " << i;
    if (i >= 0 && i < n_) m << " at (" << x[i].x << ", " << x[i].y << ", " << x[i].z << ")";
    const double dt = p_.step.dt;
    switch (st.error) {
      case 1:
        m << " has a non-finite position or velocity";
        break;
      case 2:
        m << " moves faster than " << p_.step.vmax_abort << " m/s (half a radius per step)";
        break;
      case 3:
        m << " has " << st.max_count << " neighbours within the cut-off, more than max_neighbors = "
          << p_.max_neighbors << "; raise numerics.max_neighbors";
        break;
    }
    if (st.error != 3)
      m << "; the run is unstable: try a time step of " << 0.5 * dt << " s (now " << dt << " s)";
    throw SimulationError(m.str());
  }

  // The paper's steps 1-4: cell sort, per-cell index range, 27-cell search with counts of
  // j > i, prefix sum (eq. 2), list fill (Table 1); then the reverse rows. `first`: the
  // build at set-up, which reads its slot count back to size the list.
  void build_neighbors(bool first) {
    const int old = cur_;
    cur_ ^= 1;
    const double cutoff = 2.0 * p_.particle.radius + p_.step.skin;
    exec_.for_each(n_, kernels::CellKeys{x_.data(), nview(), p_.grid});
    exec_.sort_pairs(key_.data(), key_sorted_.data(), id_.data(), id_sorted_.data(), n_, key_bits());
    cell_start_.fill_bytes(0xff);  // -1
    kernels::NeighborView nb = nview();
    nb.cell_key = key_sorted_.data();
    nb.sorted_id = id_sorted_.data();
    const kernels::BondView bv = bview();
    exec_.for_each(n_, kernels::CellRanges{key_sorted_.data(), nb, n_});
    exec_.for_each(n_, kernels::CountNeighbors{x_.data(), nb, bv, p_.grid, cutoff * cutoff, status_.data()});
    exec_.inclusive_scan(n_jgi_.data(), s_jgi_[cur_].data() + 1, n_);
    if (first) {
      std::vector<int> s;
      s_jgi_[cur_].download(s);
      reserve_list(std::max<std::size_t>(2 * static_cast<std::size_t>(s[n_]), n_));
    } else if (grow_to_ > capacity_) {
      // Growing: the old list and its springs must survive until the fill has read them.
      Buf<int> keep_l_n;
      Buf<physics::Vec3f> keep_spring;
      std::swap(keep_l_n, l_n_[old]);
      std::swap(keep_spring, spring_[sp_cur_]);
      l_n_[old].resize(0);
      const std::size_t cap = grow_to_;
      capacity_ = cap;
      l_p_.resize(cap);
      l_n_[cur_].resize(cap);
      rev_slot_.resize(cap);
      spring_[sp_cur_ ^ 1].resize(cap);
      fill_list(old, keep_l_n.data(), keep_spring.data(), cutoff);
      spring_[sp_cur_ ^ 1].resize(cap);  // the next step writes here; nothing in it is read
      l_n_[old].resize(cap);
      return;
    }
    l_n_[cur_].resize(std::max(l_n_[cur_].size(), capacity_));
    fill_list(old, l_n_[old].data(), spring_[sp_cur_].data(), cutoff);
  }

  void fill_list(int old, const int* old_l_n, const physics::Vec3f* old_spring, double cutoff) {
    kernels::NeighborView nb = nview();
    nb.cell_key = key_sorted_.data();
    nb.sorted_id = id_sorted_.data();
    const kernels::BondView bv = bview();
    exec_.for_each(1, kernels::ListGuard{s_jgi_[cur_].data(), status_.data(), n_, static_cast<int>(capacity_)});
    rev_count_.zero();
    kernels::OldList ol{s_jgi_[old].data(), old_l_n, old_spring};
    exec_.for_each(n_, kernels::FillList{x_.data(), nb, bv, ol, p_.grid, cutoff * cutoff});
    exec_.inclusive_scan(rev_count_.data(), rev_start_.data() + 1, n_);
    cursor_.zero();
    exec_.for_each(n_, kernels::FillReverse{nb, cursor_.data()});
    exec_.for_each(n_, kernels::SortReverseRows{nb});
    exec_.for_each(n_, kernels::StoreReference{pview()});
    sp_cur_ ^= 1;  // the carried-over histories, indexed by the new list, are current
    ++counters_.rebuilds;
  }

  int key_bits() const {
    const unsigned long long cells = static_cast<unsigned long long>(p_.grid.nx) * p_.grid.ny * p_.grid.nz;
    int bits = 1;
    while ((1ull << bits) < cells) ++bits;
    return bits;
  }

  Exec exec_;
  physics::SimParams p_;
  int n_;
  int nbonds_ = 0;
  int cur_ = 0;     // list buffers (s_jgi_, l_n_) of the current neighbour list
  int sp_cur_ = 0;  // spring buffer holding the current contact histories
  std::size_t capacity_ = 0, grow_to_ = 0;
  int list_total_ = 0;  // slots used at the last build the host has seen
  StepperCounters counters_;
  bool kick_pending_ = false;  // v holds the half-step velocity; the second half kick is due
  bool check_pending_ = false;
  long long check_step_ = 0;
  kernels::StepStatus status_host_{};
  int sample_every_ = 0;
  int n_members_ = 0, n_legs_ = 0, slot_ = 0;
  bool compliant_ = false;
  double margin_ = 0;
  physics::Vec3 reference_{0, 0, 0};
  physics::GridParams bucket_grid_{};
  std::vector<double> slot_time_;
  std::vector<LoadSample> host_samples_;
  Buf<float> slab_lo_, slab_hi_;
  Buf<physics::Vec3> anchor_;
  Buf<physics::Vec3f> edge_normal_;
  Buf<physics::Member> members_;
  Buf<int> bucket_start_, bucket_members_;
  Buf<physics::Vec3> leg_offset_, leg_velocity_;
  Buf<kernels::LegDynamics> leg_dyn_;
  Buf<float> loads_;
  Buf<double> sums_, samples_;
  Buf<float> render_pos_, render_key_, render_bonds_;
  Buf<int> floe_, floe_changed_, floe_legs_, floe_size_, jam_counters_;

  Buf<physics::Vec3> x_, v_, w_, f_, t_, fext_;
  Buf<physics::Vec3f> xref_;
  Buf<physics::Quat> q_;
  Buf<unsigned char> flags_;
  Buf<int> bi_, bj_, own_start_, in_start_, in_bond_;
  Buf<double> rest_;
  Buf<float> bstate_;  // kStateFields x bonds (see BondView)
  Buf<unsigned char> bstatus_;
  Buf<float> partner_;  // kPartnerFields x bonds
  Buf<unsigned> key_, key_sorted_;
  Buf<int> id_, id_sorted_, cell_start_, cell_end_, n_jgi_, l_p_;
  Buf<int> s_jgi_[2], l_n_[2];
  Buf<physics::Vec3f> spring_[2];
  Buf<int> rev_count_, rev_start_, rev_slot_, cursor_;
  Buf<kernels::StepStatus> status_;
};

}  // namespace icedem
