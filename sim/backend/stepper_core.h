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
    const std::size_t cap = static_cast<std::size_t>(n_) * p_.max_neighbors;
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
    sf_.resize(n_);
    st_.resize(n_);
    sf_.zero();
    st_.zero();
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

    // Bonds: sorted by i (HostState::finalize_bonds); CSR rows by i and by j, built once.
    std::vector<int> bi(nb), bj(nb), first(n_ + 1, 0), rstart(n_ + 1, 0), rids(nb);
    std::vector<double> rest(nb);
    for (int k = 0; k < nb; ++k) {
      bi[k] = s.bonds[k].i;
      bj[k] = s.bonds[k].j;
      rest[k] = s.bonds[k].rest;
      if (bi[k] < 0 || bj[k] >= n_ || bi[k] >= bj[k] || (k && bi[k] < bi[k - 1]))
        throw std::invalid_argument("bonds must have 0 <= i < j < n, sorted by i");
      ++first[bi[k] + 1];
      ++rstart[bj[k] + 1];
    }
    for (int i = 0; i < n_; ++i) {
      first[i + 1] += first[i];
      rstart[i + 1] += rstart[i];
    }
    std::vector<int> cur(rstart.begin(), rstart.end() - 1);
    for (int k = 0; k < nb; ++k) rids[cur[bj[k]]++] = k;  // ascending k within a row
    bi_.upload(bi);
    bj_.upload(bj);
    rest_.upload(rest);
    bstate_.upload(s.bond_state);
    bforce_.resize(nb);
    bfirst_.upload(first);
    brev_start_.upload(rstart);
    brev_ids_.upload(rids);
    nbonds_ = nb;

    const std::size_t cells = static_cast<std::size_t>(p_.grid.nx) * p_.grid.ny * p_.grid.nz;
    key_.resize(n_);
    key_sorted_.resize(n_);
    id_.resize(n_);
    id_sorted_.resize(n_);
    cell_start_.resize(cells);
    cell_end_.resize(cells);
    a_nei_.resize(cap);
    n_jgi_.resize(n_);
    for (int b = 0; b < 2; ++b) {
      s_jgi_[b].resize(n_ + 1);
      s_jgi_[b].zero();
      l_n_[b].resize(cap);
      spring_[b].resize(cap);
    }
    l_p_.resize(cap);
    pair_bond_.resize(cap);
    pair_force_.resize(cap);
    rev_count_.resize(n_);
    rev_start_.resize(n_ + 1);
    rev_start_.zero();
    rev_slot_.resize(cap);
    cursor_.resize(n_);
    status_.resize(1);
    reset_status();

    if (o.resume) {
      restore(*o.resume);
    } else {
      build_neighbors();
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
    download(c.state);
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
    l_p_.download(c.l_p);
    l_n_[cur_].download(c.l_n);
    pair_bond_.download(c.pair_bond);
    rev_start_.download(c.rev_start);
    rev_slot_.download(c.rev_slot);
    spring_[cur_].download(c.spring);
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
    c.drive = p_.step.drive_velocity;
    c.current = p_.water.current;
    return c;
  }

  void step(int nsteps) override {
    for (int s = 0; s < nsteps; ++s) {
      exec_.for_each(n_, kernels::KickDrift{pview(), drive_now(), p_.step.dt, 1.0 / p_.particle.mass,
                                            1.0 / p_.particle.inertia});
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

  void download(HostState& s) override {
    check_sizes(s);
    exec_.sync();
    x_.download(s.x);
    v_.download(s.v);
    w_.download(s.w);
    q_.download(s.q);
    f_.download(s.force);
    t_.download(s.torque);
    bstate_.download(s.bond_state);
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
    bstate_.download(b);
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
    add(x_, v_, w_, xref_, f_, t_, fext_, q_, flags_, bi_, bj_, bfirst_, brev_start_, brev_ids_, rest_,
        bstate_, bforce_, key_, key_sorted_, id_, id_sorted_, cell_start_, cell_end_, a_nei_, n_jgi_,
        l_p_, pair_bond_, s_jgi_[0], s_jgi_[1], l_n_[0], l_n_[1], spring_[0], spring_[1], pair_force_,
        rev_count_, rev_start_, rev_slot_, cursor_, status_, slab_lo_, slab_hi_, anchor_, edge_normal_,
        sf_, st_, members_, bucket_start_, bucket_members_, leg_offset_, leg_velocity_, leg_dyn_, loads_,
        sums_, samples_);
    return b + exec_.scratch_bytes();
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
    return {x_.data(),       v_.data(),       w_.data(),      xref_.data(),        f_.data(),
            t_.data(),       fext_.data(),    q_.data(),      flags_.data(),       slab_lo_.data(),
            slab_hi_.data(), anchor_.data(),  edge_normal_.data(), sf_.data(),     st_.data(),
            n_};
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
  kernels::BondView bview() {
    return {bi_.data(), bj_.data(), rest_.data(), bstate_.data(), bforce_.data(),
            bfirst_.data(), brev_start_.data(), brev_ids_.data(), nbonds_};
  }
  kernels::NeighborView nview() {
    return {key_.data(), id_.data(), cell_start_.data(), cell_end_.data(), a_nei_.data(),
            n_jgi_.data(), s_jgi_[cur_].data(), l_p_.data(), l_n_[cur_].data(), pair_bond_.data(),
            spring_[cur_].data(), pair_force_.data(), rev_count_.data(), rev_start_.data(),
            rev_slot_.data(), p_.max_neighbors};
  }

  void restore(const StepperSnapshot& c) {
    const std::size_t cap = static_cast<std::size_t>(n_) * p_.max_neighbors;
    if (c.x_ref.size() != static_cast<std::size_t>(n_) || c.s_jgi.size() != static_cast<std::size_t>(n_) + 1 ||
        c.l_n.size() != cap || c.spring.size() != cap || c.leg_offset.size() != static_cast<std::size_t>(n_legs_))
      throw std::invalid_argument("checkpoint does not match this scene (particle, neighbour or leg counts differ)");
    xref_.upload(c.x_ref);
    f_.upload(c.state.force);
    t_.upload(c.state.torque);
    s_jgi_[cur_].upload(c.s_jgi);
    l_p_.upload(c.l_p);
    l_n_[cur_].upload(c.l_n);
    pair_bond_.upload(c.pair_bond);
    rev_start_.upload(c.rev_start);
    rev_slot_.upload(c.rev_slot);
    spring_[cur_].upload(c.spring);
    if (n_legs_ > 0) {
      leg_offset_.upload(c.leg_offset);
      leg_velocity_.upload(c.leg_velocity);
    }
    counters_.steps = c.steps;
    counters_.rebuilds = c.rebuilds;
    check_step_ = c.check_step;
    check_pending_ = c.check_pending != 0;
    kernels::StepStatus st{c.status[0], c.status[1], c.status[2], c.status[3]};
    status_.upload(&st, 1);
    if (check_pending_) exec_.post_copy(status_.data(), sizeof(kernels::StepStatus));
    p_.step.drive_velocity = c.drive;
    p_.water.current = c.current;
  }

  void reset_status() { exec_.for_each(1, kernels::ResetStatus{status_.data()}); }

  // kick = false at set-up: forces of the initial state, no history increments, no kick.
  void compute_forces(bool kick) {
    const double dt = kick ? p_.step.dt : 0.0;
    if (nbonds_ > 0) exec_.for_each(nbonds_, kernels::BondForces{pview(), bview(), p_.bond, dt});
    exec_.for_each(n_, kernels::ContactForces{pview(), nview(), bstate_.data(), p_.contact,
                                              p_.particle.radius, dt});
    const bool store = kick && sample_every_ > 0 && counters_.steps % sample_every_ == 0;
    const bool record = n_legs_ > 0 && kick && (store || compliant_);
    if (n_members_ > 0)
      exec_.for_each(n_, kernels::StructureForces{pview(), sview(record), p_.structure, p_.particle.radius});
    exec_.for_each(n_, kernels::GatherKick{pview(), bview(), nview(), p_.water, p_.step.gravity,
                                           drive_now(), p_.particle.mass, p_.particle.inertia,
                                           p_.particle.radius, p_.step.damp_lin, p_.step.damp_rot,
                                           p_.step.edge_stiffness, p_.step.edge_damping, dt,
                                           n_members_ > 0 ? 1 : 0});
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
    if (st.rebuild) {
      reset_status();
      build_neighbors();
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
  // j > i, prefix sum (eq. 2), list fill (Table 1); then the reverse rows for the gather.
  void build_neighbors() {
    const int old = cur_;
    cur_ ^= 1;
    const double cutoff = 2.0 * p_.particle.radius + p_.step.skin;
    exec_.for_each(n_, kernels::CellKeys{x_.data(), nview(), p_.grid});
    exec_.sort_pairs(key_.data(), key_sorted_.data(), id_.data(), id_sorted_.data(), n_, key_bits());
    cell_start_.fill_bytes(0xff);  // -1
    kernels::NeighborView nb = nview();
    nb.cell_key = key_sorted_.data();
    nb.sorted_id = id_sorted_.data();
    exec_.for_each(n_, kernels::CellRanges{key_sorted_.data(), nb, n_});
    exec_.for_each(n_, kernels::CountNeighbors{x_.data(), nb, p_.grid, cutoff * cutoff, status_.data()});
    exec_.inclusive_scan(n_jgi_.data(), s_jgi_[cur_].data() + 1, n_);
    rev_count_.zero();
    kernels::OldList ol{s_jgi_[old].data(), l_n_[old].data(), spring_[old].data()};
    exec_.for_each(n_, kernels::FillList{nb, bview(), ol});
    exec_.inclusive_scan(rev_count_.data(), rev_start_.data() + 1, n_);
    cursor_.zero();
    exec_.for_each(n_, kernels::FillReverse{nb, cursor_.data()});
    exec_.for_each(n_, kernels::SortReverseRows{nb});
    exec_.for_each(n_, kernels::StoreReference{pview()});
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
  int cur_ = 0;
  StepperCounters counters_;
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
  Buf<physics::Vec3f> edge_normal_, sf_, st_;
  Buf<physics::Member> members_;
  Buf<int> bucket_start_, bucket_members_;
  Buf<physics::Vec3> leg_offset_, leg_velocity_;
  Buf<kernels::LegDynamics> leg_dyn_;
  Buf<double> loads_, sums_, samples_;
  Buf<float> render_pos_, render_key_, render_bonds_;
  Buf<int> floe_, floe_changed_;

  Buf<physics::Vec3> x_, v_, w_, xref_, f_, t_, fext_;
  Buf<physics::Quat> q_;
  Buf<unsigned char> flags_;
  Buf<int> bi_, bj_, bfirst_, brev_start_, brev_ids_;
  Buf<double> rest_;
  Buf<physics::BondState> bstate_;
  Buf<physics::BondForce> bforce_;
  Buf<unsigned> key_, key_sorted_;
  Buf<int> id_, id_sorted_, cell_start_, cell_end_, a_nei_, n_jgi_, l_p_, pair_bond_;
  Buf<int> s_jgi_[2], l_n_[2];
  Buf<physics::Vec3f> spring_[2];
  Buf<physics::BondForce> pair_force_;
  Buf<int> rev_count_, rev_start_, rev_slot_, cursor_;
  Buf<kernels::StepStatus> status_;
};

}  // namespace icedem
