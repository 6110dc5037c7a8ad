#pragma once
// The legs on the device: members bucketed on a grid, compliant leg states, the fixed-point
// sums of each step's leg loads, the running load interval, and the samples that wait on the
// device until the host takes them.
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/backend/kernels/structure.h"
#include "sim/backend/stepper.h"

namespace icedem::units {

template <class Exec>
class Structures {
  template <class T>
  using Buf = typename Exec::template Buffer<T>;

 public:
  Structures(Exec& exec, const physics::SimParams& p, const Structure& st) : exec_(exec) {
    n_members_ = static_cast<int>(st.members.size());
    n_legs_ = static_cast<int>(st.legs.size());
    reference_ = st.reference;
    search_margin_ = st.search_margin;
    for (const auto& leg : st.legs) leg_names_.push_back(leg.name);
    if (n_legs_ > kernels::kMaxLegs) throw std::invalid_argument("too many legs");
    if (n_members_ > 0 && !(p.structure.kn > 0))
      throw std::invalid_argument("SimParams.structure is unset: set it with structure_contact_params()");
    if (n_members_ > 0 && st.friction != p.structure.friction)
      throw std::invalid_argument(
          "Structure.friction differs from SimParams.structure.friction: set "
          "SimParams.structure = structure_contact_params(params, structure.friction)");
    bucket(st, p.particle.radius);
    legs(st);
  }

  int legs() const { return n_legs_; }
  bool any() const { return n_members_ > 0; }
  // Whether a force pass may run the last pass's LegStep beside its own particles (`before`
  // of Exec::for_each_lanes): only where every leg is rigid, so that the LegStep moves no leg
  // that the pass's contacts read. The two passes' loads then go to the two halves of the
  // sums (`parity_`), so that the LegStep takes the last pass's while this pass adds its own.
  bool defers() const { return defers_; }

  kernels::StructureView view(bool record) {
    return {members_.data(), bucket_start_.data(), bucket_members_.data(),
            bucket_grid_,    leg_offset_.data(),   leg_velocity_.data(),
            sums(),          reference_,           n_members_,
            n_legs_,         record ? 1 : 0};
  }

  // After every force pass of a step (a record step): add the step's loads to the load
  // interval, advance compliant legs, and (`store`) keep the interval's sample at `time`.
  // The work (LegStep) is left pending for the next KickDrift to take (`take_pending`), so
  // that it has no launch of its own; `settle` runs it alone where the host or a kernel
  // other than the kick needs the legs' state first.
  // Where the legs defer (defers()), the next pass adds its loads to the other half of the sums.
  void after_force_pass(bool store, double time, double dt) {
    pending_ = leg_step(store, time, dt);
    has_pending_ = true;
    if (defers_) parity_ ^= 1;
  }
  // The same work for the force pass about to be launched to take itself (the fused kick's
  // pass: Exec::for_each_lanes runs it once every particle's loads are in), so that it has no
  // launch of its own either.
  kernels::PendingLegStep for_the_pass(bool store, double time, double dt) { return {leg_step(store, time, dt), 1}; }
  // The pending LegStep for the kick to run (leg_pending = 0: none), and none pending after.
  kernels::PendingLegStep take_pending() {
    const kernels::PendingLegStep t{pending_, has_pending_ ? 1 : 0};
    has_pending_ = false;
    return t;
  }
  void settle() {
    if (!has_pending_) return;
    exec_.for_each(1, pending_);
    has_pending_ = false;
  }

  std::vector<LoadSample> take_samples() {
    flush();
    std::vector<LoadSample> out;
    out.swap(host_samples_);
    return out;
  }
  bool samples_pending() const { return slot_ > 0; }

  void save(StepperSnapshot& c) {
    settle();
    leg_offset_.download(c.leg_offset);
    leg_velocity_.download(c.leg_velocity);
    interval_.download(c.leg_interval);
  }
  void restore(const StepperSnapshot& c) {
    if (c.leg_offset.size() != static_cast<std::size_t>(n_legs_) ||
        c.leg_velocity.size() != static_cast<std::size_t>(n_legs_) || c.leg_interval.size() != interval_.size())
      throw std::invalid_argument("checkpoint does not match this scene (leg counts differ)");
    if (n_legs_ > 0) {
      leg_offset_.upload(c.leg_offset);
      leg_velocity_.upload(c.leg_velocity);
      interval_.upload(c.leg_interval);
    }
  }

  std::size_t members() const { return members_.size(); }
  std::size_t buckets() const { return bucket_start_.size() - 1; }
  std::size_t bucket_entries() const { return bucket_members_.size(); }
  std::size_t device_bytes() const {
    std::size_t b = 0;
    auto add = [&b](const auto&... bufs) { ((b += bufs.bytes()), ...); };
    add(members_, bucket_start_, bucket_members_, leg_offset_, leg_velocity_, leg_dyn_, load_sums_, interval_,
        samples_);
    return b;
  }

 private:
  // The LegStep of the force pass of `time` (a store step keeps its sample in the next slot,
  // after the full slots went to the host); a LegStep still pending runs first.
  kernels::LegStep leg_step(bool store, double time, double dt) {
    settle();
    if (store && slot_ == fields::kSampleSlots) flush();
    const kernels::LegStep ls{
        sums(),          interval_.data(), samples_.data(), leg_offset_.data(), leg_velocity_.data(),
        leg_dyn_.data(), n_legs_,          slot_,           store ? 1 : 0,      dt};
    if (store) {
      slot_time_.push_back(time);
      ++slot_;
    }
    return ls;
  }
  // The half of the sums that the pass about to run adds its loads to (always the first where
  // the legs do not defer).
  long long* sums() { return load_sums_.data() + static_cast<std::ptrdiff_t>(parity_) * 6 * n_legs_; }
  // Buckets the members on a uniform grid (cells of 4 radii, at least 1 m) over their bounding
  // boxes, inflated by the particle radius and the search margin (room for compliant motion).
  void bucket(const Structure& st, double radius) {
    const double pad = radius + st.search_margin;
    if (n_members_ == 0) {
      bucket_start_.resize(1);
      bucket_start_.zero();
      return;
    }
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
    double cell = std::max(1.0, 4.0 * radius);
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
  }

  void legs(const Structure& st) {
    std::vector<physics::LegDynamics> dyn;
    for (const auto& leg : st.legs) {
      const auto& c = leg.compliant;
      physics::Vec3 dir = c.direction;
      const double dn = physics::norm(dir);
      if (c.enabled && !(dn > 0)) throw std::invalid_argument("compliant leg: direction must be non-zero");
      if (dn > 0) dir = (1.0 / dn) * dir;
      const double damping = 2.0 * c.damping_ratio * std::sqrt(c.stiffness * c.mass);
      if (c.enabled && leg.prescribed.enabled)
        throw std::invalid_argument("leg '" + leg.name + "' is both compliant and prescribed");
      const int motion = leg.prescribed.enabled ? physics::kLegPrescribed
                         : c.enabled            ? physics::kLegCompliant
                                                : physics::kLegRigid;
      dyn.push_back({c.mass, c.stiffness, damping, dir, motion, leg.prescribed.velocity, c.preload});
      defers_ = defers_ && motion == physics::kLegRigid;
    }
    leg_dyn_.upload(dyn);
    leg_offset_.resize(n_legs_);
    leg_velocity_.resize(n_legs_);
    leg_offset_.zero();
    leg_velocity_.zero();
    load_sums_.resize(static_cast<std::size_t>(n_legs_) * 6 * (defers_ ? 2 : 1));
    load_sums_.zero();
    const std::size_t rows = n_legs_ ? static_cast<std::size_t>(n_legs_) + 1 : 0;  // the legs and the rig
    interval_.resize(rows * fields::kLegIntervalDoubles);
    interval_.zero();
    samples_.resize(static_cast<std::size_t>(fields::kSampleSlots) * rows * fields::kLegSampleDoubles);
  }

  void flush() {
    settle();
    if (slot_ == 0) return;
    std::vector<double> raw;
    exec_.sync();
    samples_.download(raw);
    namespace f = fields;
    const std::size_t rows = static_cast<std::size_t>(n_legs_) + 1;
    auto vec = [](const double* o) { return physics::Vec3{o[0], o[1], o[2]}; };
    for (int k = 0; k < slot_; ++k) {
      LoadSample ls{slot_time_[k], {}};
      for (int l = 0; l < n_legs_; ++l) {
        const double* o = raw.data() + (static_cast<std::size_t>(k) * rows + l) * f::kLegSampleDoubles;
        LegLoad g;
        g.force = vec(o + f::kSampleNow);
        g.moment = vec(o + f::kSampleNow + 3);
        g.offset = vec(o + f::kSampleOffset);
        // The members were bucketed where they stood, padded by the search margin: a leg moved
        // further would pass through particles its buckets no longer list, unseen.
        if (n_members_ > 0 && physics::norm(g.offset) > search_margin_)
          throw std::runtime_error(
              "leg '" + leg_names_[static_cast<std::size_t>(l)] + "' moved " + std::to_string(physics::norm(g.offset)) +
              " m from where its members were bucketed, beyond structure.search_margin = " +
              std::to_string(search_margin_) + " m: its contacts would be missed; raise structure.search_margin");
        g.mean_force = vec(o + f::kSampleMean);
        g.mean_moment = vec(o + f::kSampleMean + 3);
        g.max_force = vec(o + f::kSampleMax);
        g.max_moment = vec(o + f::kSampleMax + 3);
        g.min_force = vec(o + f::kSampleMin);
        g.min_moment = vec(o + f::kSampleMin + 3);
        g.max_horizontal = o[f::kSampleMaxHorizontal];
        ls.legs.push_back(g);
      }
      const double* r = raw.data() + (static_cast<std::size_t>(k) * rows + n_legs_) * f::kLegSampleDoubles;
      ls.rig = {r[f::kSampleRigShearMean], r[f::kSampleRigShearMax], r[f::kSampleRigOverturningMean],
                r[f::kSampleRigOverturningMax]};
      ls.steps = static_cast<int>(r[f::kSampleRigSteps]);
      host_samples_.push_back(std::move(ls));
    }
    slot_ = 0;
    slot_time_.clear();
  }

  Exec& exec_;
  int n_members_ = 0, n_legs_ = 0, slot_ = 0;
  bool defers_ = true;  // every leg rigid (defers())
  int parity_ = 0;      // the half of load_sums_ that the next pass adds to (sums())
  kernels::LegStep pending_{};
  bool has_pending_ = false;  // pending_ has not run yet
  physics::Vec3 reference_{0, 0, 0};
  double search_margin_ = 0;  // m, how far a leg may move from where its members were bucketed
  std::vector<std::string> leg_names_;
  physics::GridParams bucket_grid_{};
  std::vector<double> slot_time_;
  std::vector<LoadSample> host_samples_;
  Buf<physics::Member> members_;
  Buf<int> bucket_start_, bucket_members_;
  Buf<physics::Vec3> leg_offset_, leg_velocity_;
  Buf<physics::LegDynamics> leg_dyn_;
  Buf<long long> load_sums_;
  Buf<double> interval_, samples_;
};

}  // namespace icedem::units
