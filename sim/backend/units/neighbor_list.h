#pragma once
// The paper's neighbour list on the device (steps 1-4 and Table 1): cell sort, per-cell index
// range, 27-cell search with counts of j > i, prefix sum (eq. 2), list fill with the contact
// histories carried over, and the reverse rows. Double-buffered: a build writes the other
// copy of s_jgi, L_n and the springs and then makes it current.
#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "sim/backend/kernels/neighbor.h"
#include "sim/backend/stepper.h"
#include "sim/physics/bond_law.h"

namespace icedem::units {

template <class Exec>
class NeighborList {
  template <class T>
  using Buf = typename Exec::template Buffer<T>;

 public:
  NeighborList(Exec& exec, const physics::SimParams& p, int n) : exec_(exec), p_(p), n_(n) {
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
  }

  // The view of the current list; `spring` is read, `spring_next` written by the force pass.
  kernels::NeighborView view() {
    return {key_.data(),
            id_.data(),
            cell_start_.data(),
            cell_end_.data(),
            n_jgi_.data(),
            s_jgi_[cur_].data(),
            l_p_.data(),
            l_n_[cur_].data(),
            spring_[sp_cur_].data(),
            spring_[sp_cur_ ^ 1].data(),
            rev_count_.data(),
            rev_start_.data(),
            rev_slot_.data(),
            p_.max_neighbors,
            static_cast<int>(capacity_)};
  }
  // After a force pass: the springs it wrote are current.
  void swap_springs() { sp_cur_ ^= 1; }

  // `first`: the build at set-up. Every build reads its slot count back after the prefix sum
  // (one wait for the device a rebuild) and grows the list before the fill, so that no build
  // writes past the slots held however fast the ice compacts between two builds.
  void build(bool first, kernels::ParticleView pv, const kernels::BondView& bv, kernels::StepStatus* status) {
    const int old = cur_;
    cur_ ^= 1;
    const kernels::Reach reach = reach_of(pv);
    exec_.for_each(n_, kernels::CellKeys{pv.x, view(), p_.grid});
    exec_.sort_pairs(key_.data(), key_sorted_.data(), id_.data(), id_sorted_.data(), n_, key_bits());
    cell_start_.fill_bytes(0xff);  // -1
    const kernels::NeighborView nb = sorted_view();
    exec_.for_each(n_, kernels::CellRanges{key_sorted_.data(), nb, n_});
    exec_.for_each(n_, kernels::CountNeighbors{pv.x, nb, bv, p_.grid, reach, status});
    exec_.inclusive_scan(n_jgi_.data(), s_jgi_[cur_].data() + 1, n_);
    const std::size_t need = static_cast<std::size_t>(s_jgi_[cur_].read(n_));
    list_total_ = static_cast<int>(need);
    if (first) {
      reserve(std::max<std::size_t>(2 * need, n_));
    } else if (need > capacity_) {
      // Growing to twice the need: the old list and its springs must survive until the fill
      // has read them.
      Buf<int> keep_l_n;
      Buf<physics::Vec3f> keep_spring;
      std::swap(keep_l_n, l_n_[old]);
      std::swap(keep_spring, spring_[sp_cur_]);
      l_n_[old].resize(0);
      const std::size_t cap = 2 * need;
      capacity_ = cap;
      l_p_.resize(cap);
      l_n_[cur_].resize(cap);
      rev_slot_.resize(cap);
      spring_[sp_cur_ ^ 1].resize(cap);
      fill(old, keep_l_n.data(), keep_spring.data(), reach, pv, bv, status);
      spring_[sp_cur_ ^ 1].resize(cap);  // the next step writes here; nothing in it is read
      l_n_[old].resize(cap);
      return;
    }
    l_n_[cur_].resize(std::max(l_n_[cur_].size(), capacity_));
    fill(old, l_n_[old].data(), spring_[sp_cur_].data(), reach, pv, bv, status);
  }

  // The used slots of the current list, for a snapshot.
  void save(StepperSnapshot& c) {
    s_jgi_[cur_].download(c.s_jgi);
    const std::size_t used = static_cast<std::size_t>(c.s_jgi[n_]);
    l_p_.download(c.l_p);
    l_n_[cur_].download(c.l_n);
    rev_start_.download(c.rev_start);
    rev_slot_.download(c.rev_slot);
    spring_[sp_cur_].download(c.spring);
    for (auto* v : {&c.l_p, &c.l_n, &c.rev_slot}) v->resize(used);
    c.spring.resize(used);
  }
  void restore(const StepperSnapshot& c) {
    if (c.s_jgi.size() != static_cast<std::size_t>(n_) + 1 || c.rev_start.size() != static_cast<std::size_t>(n_) + 1)
      throw std::invalid_argument("checkpoint does not match this scene (particle counts differ)");
    const std::size_t used = static_cast<std::size_t>(c.s_jgi[n_]);
    if (c.l_p.size() != used || c.l_n.size() != used || c.rev_slot.size() != used || c.spring.size() != used)
      throw std::invalid_argument("checkpoint's neighbour list is inconsistent");
    s_jgi_[cur_].upload(c.s_jgi);
    rev_start_.upload(c.rev_start);
    list_total_ = static_cast<int>(used);
    reserve(std::max<std::size_t>(2 * used, n_));
    l_p_.upload_into(c.l_p);
    l_n_[cur_].upload_into(c.l_n);
    rev_slot_.upload_into(c.rev_slot);
    spring_[sp_cur_].upload_into(c.spring);
  }

  int slots_used() const { return list_total_; }
  std::size_t capacity() const { return capacity_; }
  std::size_t cells() const { return cell_start_.size(); }
  std::size_t device_bytes() const {
    std::size_t b = 0;
    auto add = [&b](const auto&... bufs) { ((b += bufs.bytes()), ...); };
    add(key_, key_sorted_, id_, id_sorted_, cell_start_, cell_end_, n_jgi_, l_p_, s_jgi_[0], s_jgi_[1], l_n_[0],
        l_n_[1], spring_[0], spring_[1], rev_count_, rev_start_, rev_slot_, cursor_);
    return b;
  }

 private:
  kernels::NeighborView sorted_view() {
    kernels::NeighborView nb = view();
    nb.cell_key = key_sorted_.data();
    nb.sorted_id = id_sorted_.data();
    return nb;
  }

  // Slot storage of the list for `cap` slots. The spring buffer being read keeps its size
  // and contents until the next build has carried its histories over.
  void reserve(std::size_t cap) {
    if (cap <= capacity_) return;
    capacity_ = cap;
    l_p_.resize(cap);
    l_n_[cur_].resize(cap);
    l_n_[cur_ ^ 1].resize(cap);  // nothing of the other copy is read before the next build writes it
    rev_slot_.resize(cap);
    spring_[sp_cur_].resize(cap);
    spring_[sp_cur_ ^ 1].resize(cap);
  }

  kernels::Reach reach_of(const kernels::ParticleView& pv) const {
    return {pv.crush, 2.0 * p_.particle.radius + p_.step.skin, physics::pulverised_depth(p_.particle.radius)};
  }

  void fill(int old, const int* old_l_n, const physics::Vec3f* old_spring, const kernels::Reach& reach,
            kernels::ParticleView pv, const kernels::BondView& bv, kernels::StepStatus* status) {
    const kernels::NeighborView nb = sorted_view();
    exec_.for_each(1, kernels::ListGuard{s_jgi_[cur_].data(), status, n_, static_cast<int>(capacity_)});
    rev_count_.zero();
    const kernels::OldList ol{s_jgi_[old].data(), old_l_n, old_spring};
    exec_.for_each(n_, kernels::FillList{pv.x, nb, bv, ol, p_.grid, reach});
    exec_.inclusive_scan(rev_count_.data(), rev_start_.data() + 1, n_);
    cursor_.zero();
    exec_.for_each(n_, kernels::FillReverse{nb, cursor_.data()});
    exec_.for_each(n_, kernels::SortReverseRows{nb});
    exec_.for_each(n_, kernels::StoreReference{pv});
    sp_cur_ ^= 1;  // the carried-over histories, indexed by the new list, are current
  }

  int key_bits() const {
    const unsigned long long cells = static_cast<unsigned long long>(p_.grid.nx) * p_.grid.ny * p_.grid.nz;
    int bits = 1;
    while ((1ull << bits) < cells) ++bits;
    return bits;
  }

  Exec& exec_;
  const physics::SimParams& p_;
  int n_;
  int cur_ = 0;     // list buffers (s_jgi_, l_n_) of the current neighbour list
  int sp_cur_ = 0;  // spring buffer holding the current contact histories
  std::size_t capacity_ = 0;
  int list_total_ = 0;  // slots used by the last build
  Buf<unsigned> key_, key_sorted_;
  Buf<int> id_, id_sorted_, cell_start_, cell_end_, n_jgi_, l_p_;
  Buf<int> s_jgi_[2], l_n_[2];
  Buf<physics::Vec3f> spring_[2];
  Buf<int> rev_count_, rev_start_, rev_slot_, cursor_;
};

}  // namespace icedem::units
