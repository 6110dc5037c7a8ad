#pragma once
// The stepper, written once against an execution policy `Exec` (cpu::Exec or cuda::Exec)
// that supplies buffers, for_each, a stable key-value sort, scans and reductions. It composes
// the units of sim/backend/units (particles and bonds, neighbour list, structures, analysis,
// render packing) and owns the step loop, the status check and the snapshot. Included by
// exactly one .cpp (cpu) and one .cu (cuda) that instantiate it.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/backend/units/analysis.h"
#include "sim/backend/units/neighbor_list.h"
#include "sim/backend/units/particles.h"
#include "sim/backend/units/render_packer.h"
#include "sim/backend/units/structures.h"

namespace icedem {

template <class Exec>
class StepperCore final : public Stepper {
  template <class T>
  using Buf = typename Exec::template Buffer<T>;

 public:
  StepperCore(const HostState& s, const physics::SimParams& p, const StepperOptions& o)
      : p_(checked(p, s)),
        sample_every_(o.sample_every),
        particles_(exec_, s, p_),
        list_(exec_, p_, particles_.size()),
        structures_(exec_, p_, o.structure),
        analysis_(exec_, particles_.size()),
        render_(exec_) {
    status_.resize(1);
    status_.zero();
    reset_status();
    if (o.resume) {
      restore(*o.resume);
    } else {
      list_.build(true, particles_.view(), particles_.bond_view(), status_.data());
      ++counters_.rebuilds;
      check_build();
      compute_forces(false);
    }
  }

  // With the kick fused (particles_.fuses_kick()), every force pass but the call's last takes
  // the next step's kick and drift, so that a step is one pass; the last is a plain force
  // pass, so that between calls the state is as without (forces stored, the half kick due).
  void step(int nsteps) override {
    const bool fuse = particles_.fuses_kick();
    for (int s = 0; s < nsteps; ++s) {
      if (!fuse || s == 0) kick_drift();  // else the last pass took it
      ++counters_.steps;
      if (counters_.steps % kCheckInterval == 0) {
        // Act on the check launched kCheckInterval steps ago (the device is ahead of the
        // host by at most that much), then launch the next one.
        if (check_pending_) act_on_status();
        launch_check();
        exec_.post_copy(status_.data(), sizeof(kernels::StepStatus));
        check_pending_ = true;
        check_step_ = counters_.steps;
      }
      compute_forces(true, fuse && s + 1 < nsteps);
    }
  }
  void finish() override { exec_.sync(); }

  // The state at the end of the last step: the pending second half kick is applied to the
  // copy, as the next KickDrift will apply it on the device.
  void download(HostState& s) override {
    gather_if_pending();
    particles_.download(s);
    if (!kick_pending_) return;
    const physics::Vec3 drive = drive_now();
    for (std::size_t i = 0; i < s.size(); ++i)
      physics::half_kick(s.flags[i], s.v[i], s.w[i], s.force[i], s.torque[i], h_m(), h_i(), drive);
  }

  std::vector<LoadSample> take_load_samples() override { return structures_.take_samples(); }
  void set_drive_velocity(physics::Vec3 v) override { p_.step.drive_velocity = v; }
  void set_current(physics::Vec3 u) override { p_.water.current = u; }
  double time() const override { return static_cast<double>(counters_.steps) * p_.step.dt; }
  std::size_t broken_bonds() override { return particles_.broken_bonds(); }
  const physics::SimParams& params() const override { return p_; }
  std::string device_name() const override { return exec_.device_name(); }
  Backend backend() const override { return Exec::kBackend; }
  ListStats list_stats() const override {
    return {particles_.bonds(), list_.slots_used(),       list_.capacity(),    counters_.rebuilds,
            counters_.steps,    counters_.timed_rebuilds, counters_.rebuild_ms};
  }
  Extremes extremes() override {
    if (check_pending_) act_on_status();
    exec_.post_copy(status_.data(), sizeof(kernels::StepStatus));
    exec_.wait_copy(&status_host_);
    const kernels::StepStatus& st = status_host_;
    return {physics::float_from_order_bits(st.max_speed_bits),
            physics::float_from_order_bits(st.max_speed_after_ramp_bits),
            physics::float_from_order_bits(st.max_height_bits), fastest_of(st)};
  }
  DeviceSizes device_sizes() const override {
    DeviceSizes z;
    z.particles = particles_.size();
    z.bonds = particles_.bonds();
    z.slots = list_.capacity();
    z.cells = list_.cells();
    z.legs = structures_.legs();
    z.members = structures_.any() ? structures_.members() : 0;
    z.buckets = structures_.buckets();
    z.bucket_entries = structures_.bucket_entries();
    z.scratch_bytes = exec_.scratch_bytes();
    z.bond_shares = p_.bond_shares;
    z.fused_kick = p_.fused_kick;
    return z;
  }
  std::size_t device_bytes() const override {
    return particles_.device_bytes() + list_.device_bytes() + structures_.device_bytes() + analysis_.device_bytes() +
           render_.device_bytes() + status_.bytes() + exec_.scratch_bytes();
  }

  void pack_render(const RenderPack& r) override {
    const int* floe =
        r.mode == render_contract::ColorMode::kFloe ? analysis_.label_floes(particles_.bond_view()) : analysis_.floes();
    render_.pack(r, particles_.view(), particles_.bond_view(), floe, analysis_.jammed(), p_);
  }
  void pack_render_host(std::vector<float>& pos, std::vector<float>& key, std::vector<float>& bonds,
                        physics::Vec3 origin, render_contract::ColorMode mode, float frame) override {
    render_.pack_host(pos, key, bonds, particles_.size(), particles_.bonds(), [&](render_contract::RenderBuffers b) {
      pack_render({b.pos_radius, b.key, b.bond_state, origin, mode, frame});
    });
  }
  std::vector<int> floe_labels() override { return analysis_.floe_labels(particles_.bond_view()); }
  JamStats jam_stats(const std::vector<std::pair<double, double>>& zone, double reach) override {
    structures_.settle();  // compliant legs where the last force pass left them
    JamStats js = analysis_.jam_stats(zone, reach, particles_.view(), particles_.bond_view(), structures_.view(false),
                                      p_.particle.radius);
    js.time = time();
    return js;
  }

  StepperSnapshot snapshot() override {
    if (structures_.samples_pending()) throw std::logic_error("take the load samples before a snapshot");
    StepperSnapshot c;
    gather_if_pending();  // the snapshot's forces are whole, and a resume gathers nothing
    particles_.save(c);
    list_.save(c);
    structures_.save(c);
    c.kick_pending = kick_pending_ ? 1 : 0;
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
    c.status[5] = st.max_speed_bits;
    c.status[6] = st.max_speed_after_ramp_bits;
    c.status[7] = st.max_height_bits;
    c.fastest_key = st.fastest_after_ramp;
    c.fastest_read = st.fastest_read;
    c.fastest = fastest_of(st);
    c.drive = p_.step.drive_velocity;
    c.current = p_.water.current;
    c.anchor_shift = anchor_shift_;
    return c;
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
    // The particle step with its gather, launched alone here (a run's KickDrift takes it).
    auto part = [&](int parts) {
      return per_step([&] {
        particle_step(p_.step.dt, false, parts);
        gather_if_pending();
      });
    };
    pt.particle_step_ms = part(kernels::kPartAll);
    pt.bonds_ms = pt.particle_step_ms - part(kernels::kPartAll & ~kernels::kPartBonds);
    pt.contacts_ms = pt.particle_step_ms - part(kernels::kPartAll & ~kernels::kPartContacts);
    pt.structure_ms = pt.particle_step_ms - part(kernels::kPartAll & ~kernels::kPartStructure);
    pt.water_kick_ms = part(0);
    if (structures_.legs() > 0)
      pt.load_record_ms = per_step([&] {
                            particle_step(p_.step.dt, true, kernels::kPartAll);
                            gather_if_pending();
                            structures_.after_force_pass(false, time(), p_.step.dt);
                          }) -
                          pt.particle_step_ms;
    pt.neighbor_build_ms = exec_.time_ms([&] {
      list_.build(false, particles_.view(), particles_.bond_view(), status_.data());
      ++counters_.rebuilds;
    });
    pt.check_ms = per_step([&] { launch_check(); });
    const render_contract::RenderBuffers b = render_.scratch(particles_.size(), particles_.bonds());
    pt.render_pack_ms = per_step([&] {
      pack_render({b.pos_radius, b.key, b.bond_state, {0, 0, 0}, render_contract::ColorMode::kBondState, 0.f});
    });
    reset_status();
    return pt;
  }

 private:
  static constexpr int kCheckInterval = 10;

  static const physics::SimParams& checked(const physics::SimParams& p, const HostState& s) {
    if (s.size() == 0) throw std::invalid_argument("no particles to simulate");
    if (p.max_neighbors < 1) throw std::invalid_argument("max_neighbors must be positive");
    return p;
  }

  void restore(const StepperSnapshot& c) {
    particles_.restore(c);
    list_.restore(c);
    structures_.restore(c);
    counters_.steps = c.steps;
    counters_.rebuilds = c.rebuilds;
    kick_pending_ = c.kick_pending != 0;
    check_step_ = c.check_step;
    check_pending_ = c.check_pending != 0;
    kernels::StepStatus st{};
    st.rebuild = c.status[0];
    st.error = c.status[1];
    st.error_particle = c.status[2];
    st.max_count = c.status[3];
    st.list_total = c.status[4];
    st.max_speed_bits = c.status[5];
    st.max_speed_after_ramp_bits = c.status[6];
    st.max_height_bits = c.status[7];
    st.fastest_after_ramp = c.fastest_key;
    st.fastest_read = c.fastest_read;
    const FastestParticle& f = c.fastest;
    st.fastest = {
        f.time,  {f.x.x, f.x.y, f.x.z}, {f.v.x, f.v.y, f.v.z}, static_cast<float>(f.crushed_depth), f.particle,
        f.bonds, f.intact_bonds};
    status_.upload(&st, 1);
    if (check_pending_) exec_.post_copy(status_.data(), sizeof(kernels::StepStatus));
    p_.step.drive_velocity = c.drive;
    p_.water.current = c.current;
    anchor_shift_ = c.anchor_shift;
  }

  // The drive velocity now: ramped linearly from zero over drive_ramp seconds.
  physics::Vec3 drive_now() const {
    const double r = p_.step.drive_ramp > 0 ? std::min(1.0, time() / p_.step.drive_ramp) : 1.0;
    return r * p_.step.drive_velocity;
  }
  double h_m() const { return 0.5 * p_.step.dt / p_.particle.mass; }
  double h_i() const { return 0.5 * p_.step.dt / p_.particle.inertia; }
  float crush_max() const { return static_cast<float>(physics::kMaxCrush * p_.particle.radius); }  // m

  void gather_if_pending() {
    if (!gather_pending_) return;
    exec_.for_each(particles_.size(), kernels::BondGather{particles_.view(), particles_.bond_view()});
    gather_pending_ = false;
  }

  void reset_status() { exec_.for_each(1, kernels::ResetStatus{status_.data()}); }
  void launch_check() {
    exec_.for_each(particles_.size(), kernels::CheckStatus{particles_.view(), status_.data(), 0.5 * p_.step.skin,
                                                           2.0 * kCheckInterval * p_.step.dt, p_.step.vmax_abort,
                                                           p_.water.level, time() > p_.step.drive_ramp ? 1 : 0});
    // A new fastest particle after the ramp, read as this check saw it (one thread).
    exec_.for_each(1, kernels::ReadFastest{particles_.view(), particles_.bond_view(), status_.data(), time()});
  }

  // The driven band and the far-field ice beyond the lateral edges drift together: the
  // edge springs' anchors move with the drive (docs/model.md, "Drive and boundaries").
  void kick_drift() {
    const physics::Vec3 drive = drive_now();
    exec_.for_each(particles_.size(), kernels::KickDrift{particles_.view(), particles_.bond_view(), drive, p_.step.dt,
                                                         h_m(), h_i(), crush_max(), kick_pending_ ? 1 : 0,
                                                         gather_pending_ ? 1 : 0, structures_.take_pending()});
    anchor_shift_ += p_.step.dt * drive;
    kick_pending_ = false;
    gather_pending_ = false;
  }

  // The fused particle step (the gather of the bond shares computed by their owners is left
  // to the next kick, where they are gathered); then the freshly written bond states and
  // contact springs are current.
  // `fuse`: the pass also takes the next step's kick and drift (KickDrift's, into the next
  // buffers; the drive's travel counted here as kick_drift counts it).
  // `then`: the pass's own LegStep, run once every particle's loads are in (the fused kick's).
  // `before`: the last pass's LegStep, run beside the particles (rigid legs: compute_forces).
  void particle_step(double dt, bool record, int parts, bool fuse = false, const kernels::PendingLegStep& then = {},
                     const kernels::PendingLegStep& before = {}) {
    structures_.settle();  // a LegStep no kick has taken (the profiler's repeated passes)
    const kernels::ParticleView pv = particles_.view();
    const kernels::BondView bv = particles_.force_pass_view();
    exec_.for_each_lanes(
        pv.n, p_.particle_lanes,
        kernels::ParticleStep{pv,
                              bv,
                              list_.view(),
                              structures_.view(record),
                              p_.bond,
                              p_.contact,
                              p_.structure,
                              p_.water,
                              p_.step.gravity,
                              p_.particle.mass,
                              p_.particle.inertia,
                              p_.particle.radius,
                              p_.step.damp_lin,
                              p_.step.damp_rot,
                              p_.step.edge_stiffness,
                              p_.step.edge_damping_ratio,
                              anchor_shift_,
                              drive_now(),
                              dt,
                              parts,
                              physics::pulverised_depth(p_.particle.radius),
                              kernels::FusedKick{fuse ? 1 : 0, h_m(), h_i(), drive_now(), crush_max()}},
        then, before);
    // The other particles' shares of the bonds are gathered by the next KickDrift (or by
    // gather_if_pending where the host reads the forces first), unless they computed them.
    const bool bonds = (parts & kernels::kPartBonds) && bv.n;
    if (bonds) particles_.bonds_computed();
    gather_pending_ = bonds && !particles_.recomputes_shares();
    list_.swap_springs();
    kick_pending_ = dt > 0;
    if (fuse) {
      particles_.kinematics_computed();
      anchor_shift_ += p_.step.dt * drive_now();
      kick_pending_ = false;
    }
  }

  // kick = false at set-up: forces of the initial state, no history increments, no kick.
  // fuse: the pass takes the next kick and drift too (step).
  void compute_forces(bool kick, bool fuse = false) {
    const double dt = kick ? p_.step.dt : 0.0;
    const bool store = kick && sample_every_ > 0 && counters_.steps % sample_every_ == 0;
    const bool record = structures_.legs() > 0 && kick;  // every step counts in the load interval
    // Where every leg is rigid, the pass runs the last pass's LegStep (one that no kick took:
    // the fused kick's passes) beside its particles, on a block of its own, and leaves its own
    // to the next pass or kick: its loads change no leg the next pass meets. Otherwise a pass
    // that takes the next kick also takes its own LegStep once every particle's loads are in,
    // which that kick would have run; any other leaves it to the next KickDrift. One launch a
    // step either way.
    if (record && fuse && !structures_.defers()) {
      particle_step(dt, record, kernels::kPartAll, fuse, structures_.for_the_pass(store, time(), p_.step.dt));
      return;
    }
    const kernels::PendingLegStep before =
        structures_.defers() ? structures_.take_pending() : kernels::PendingLegStep{};
    particle_step(dt, record, kernels::kPartAll, fuse, {}, before);
    if (record) structures_.after_force_pass(store, time(), p_.step.dt);
  }

  void act_on_status() {
    exec_.wait_copy(&status_host_);
    check_pending_ = false;
    const kernels::StepStatus st = status_host_;
    if (st.error) raise(st, check_step_);
    if (st.rebuild) {
      reset_status();
      // Timed (the build already waits for its count; this adds a wait at its end).
      counters_.rebuild_ms +=
          exec_.time_ms([&] { list_.build(false, particles_.view(), particles_.bond_view(), status_.data()); });
      ++counters_.rebuilds;
      ++counters_.timed_rebuilds;
    }
  }

  // The fastest particle's reading in a status (none before the first after the ramp).
  static FastestParticle fastest_of(const kernels::StepStatus& st) {
    FastestParticle f;
    if (st.fastest_read == 0) return f;
    const kernels::FastestReading& r = st.fastest;
    f.time = r.time;
    f.x = {r.x[0], r.x[1], r.x[2]};
    f.v = {r.v[0], r.v[1], r.v[2]};
    f.crushed_depth = r.crushed_depth;
    f.particle = r.particle;
    f.bonds = r.bonds;
    f.intact_bonds = r.intact_bonds;
    return f;
  }

  void check_build() {
    exec_.post_copy(status_.data(), sizeof(kernels::StepStatus));
    exec_.wait_copy(&status_host_);
    if (status_host_.error) raise(status_host_, counters_.steps);
  }

  [[noreturn]] void raise(const kernels::StepStatus& st, long long step) {
    std::ostringstream m;
    m << "step " << step << ": ";
    const int i = st.error_particle;
    auto particle = [&] {
      StepperSnapshot c;
      particles_.save(c);
      const HostState& s = c.state;
      m << "particle " << i;
      if (i >= 0 && i < particles_.size()) m << " at (" << s.x[i].x << ", " << s.x[i].y << ", " << s.x[i].z << ")";
    };
    const double dt = p_.step.dt;
    const char* unstable = "; the run is unstable: try a time step of ";
    switch (st.error) {
      case kernels::kErrorNonFinite:
        particle();
        m << " has a non-finite position or velocity" << unstable << 0.5 * dt << " s (now " << dt << " s)";
        break;
      case kernels::kErrorTooFast:
        particle();
        m << " moves faster than " << p_.step.vmax_abort << " m/s (half a radius per step)" << unstable << 0.5 * dt
          << " s (now " << dt << " s)";
        break;
      case kernels::kErrorNeighbors:
        particle();
        m << " has " << st.max_count << " neighbours within the cut-off, more than max_neighbors = " << p_.max_neighbors
          << "; raise numerics.max_neighbors";
        break;
      case kernels::kErrorListSlots:
        // Each build grows the list to its count before the fill: this would be an internal error.
        m << "the neighbour list build needed " << st.list_total << " slots, more than the " << list_.capacity()
          << " held";
        break;
      default:
        m << "unknown device error code " << st.error;
    }
    throw SimulationError(m.str());
  }

  Exec exec_;
  physics::SimParams p_;
  int sample_every_ = 0;
  units::Particles<Exec> particles_;
  units::NeighborList<Exec> list_;
  units::Structures<Exec> structures_;
  units::Analysis<Exec> analysis_;
  units::RenderPacker<Exec> render_;
  StepperCounters counters_;
  bool kick_pending_ = false;    // v holds the half-step velocity; the second half kick is due
  bool gather_pending_ = false;  // the last force pass's bond shares are not yet in force/torque
  bool check_pending_ = false;
  long long check_step_ = 0;
  kernels::StepStatus status_host_{};
  physics::Vec3 anchor_shift_{0, 0, 0};
  Buf<kernels::StepStatus> status_;
};

}  // namespace icedem
