#pragma once
// Execution policy of the cpu backend: host vectors, OpenMP loops, std sort and scan.
#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include "sim/backend/kernels/integrate.h"
#include "sim/backend/stepper.h"

namespace icedem::cpu {

template <class T>
class HostBuffer {
 public:
  // As DeviceBuffer::resize: a new size drops the contents (they are filled with 0xA5 bytes,
  // so that code relying on them fails on the CPU as it would on the GPU); the same size
  // keeps them.
  void resize(std::size_t n) {
    if (n == v_.size()) return;
    std::vector<T>(n).swap(v_);
    if (n) std::memset(static_cast<void*>(v_.data()), 0xA5, n * sizeof(T));
  }
  void upload(const std::vector<T>& src) { v_ = src; }
  void upload(const T* src, std::size_t n) { v_.assign(src, src + n); }
  void upload_into(const std::vector<T>& src) {
    if (src.size() > v_.size()) throw std::logic_error("upload_into: source larger than the buffer");
    std::copy(src.begin(), src.end(), v_.begin());
  }
  void download(std::vector<T>& dst) const { dst = v_; }
  T read(std::size_t i) const { return v_.at(i); }
  void zero() { std::memset(static_cast<void*>(v_.data()), 0, v_.size() * sizeof(T)); }
  void fill_bytes(unsigned char b) { std::memset(static_cast<void*>(v_.data()), b, v_.size() * sizeof(T)); }
  T* data() { return v_.data(); }
  const T* data() const { return v_.data(); }
  std::size_t size() const { return v_.size(); }
  std::size_t bytes() const { return v_.size() * sizeof(T); }

 private:
  std::vector<T> v_;
};

struct Exec {
  template <class T>
  using Buffer = HostBuffer<T>;
  static constexpr Backend kBackend = Backend::kCpu;

  template <class F>
  void for_each(int n, const F& f) {
    kernels::check_functor<F>();
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; ++i) f(i);
  }

  // Whether for_each_block runs the block form (the CPU's) or a particle at a time (the
  // GPU's form); a test holds the two to the same bits.
  static inline bool force_pass_in_blocks = true;

  // The functor's block(i0, i1, scratch) over blocks of kBlock items, each thread with its
  // own scratch for the bonds a block owns (`bonds_of(i0, i1)`); the block form lets the
  // compiler vectorise the bond law across bonds (kernels::ParticleStep::block).
  // Compiled twice, for AVX2 and for any x86-64, the loader picking the machine's (GCC's
  // function multiversioning). AVX2 brings no fused multiply-add, so both give the same bits.
  template <class F>
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
  __attribute__((target_clones("avx2", "default")))
#endif
  void
  for_each_block(int n, const F& f) {
    kernels::check_functor<F>();
    if (!force_pass_in_blocks) {  // the GPU's form, a particle at a time (for the test)
      for_each(n, f);
      return;
    }
    constexpr int kBlock = 256;
    const int blocks = (n + kBlock - 1) / kBlock;
#pragma omp parallel
    {
      std::vector<float> out;
      std::vector<int> held;
      // Blocks differ in cost (broken bonds are computed as contacts): taken as they come.
#pragma omp for schedule(dynamic, 4)
      for (int q = 0; q < blocks; ++q) {
        const int i0 = q * kBlock, i1 = std::min(n, i0 + kBlock);
        const int need = f.bonds_of(i0, i1);
        if (static_cast<int>(held.size()) < need) {
          held.resize(need);
          out.resize(static_cast<std::size_t>(kernels::BondBlockScratch::kForceFloats) * need);
        }
        kernels::BondBlockScratch w{held.data(), out.data(), static_cast<int>(held.size())};
        f.block(i0, i1, w);
      }
    }
  }

  // The force pass with `lanes` CUDA threads a particle: the CPU runs `before` (the last
  // pass's LegStep, which the GPU runs beside the particles: it reads none of their writes),
  // the pass's block form, then `then` (the pass's own LegStep, where it runs one: run = 1)
  // once every particle is done.
  template <class F>
  void for_each_lanes(int n, int /*lanes*/, const F& f, const kernels::PendingLegStep& then = {},
                      const kernels::PendingLegStep& before = {}) {
    if (before.run) before.leg(0);
    for_each_block(n, f);
    if (then.run) then.leg(0);
  }

  // Stable sort of (key, value) by key: equal keys keep their input order, as CUB's radix sort.
  void sort_pairs(const unsigned* keys_in, unsigned* keys_out, const int* vals_in, int* vals_out, int n,
                  int /*key_bits*/) {
    order_.resize(n);
    std::iota(order_.begin(), order_.end(), 0);
    std::stable_sort(order_.begin(), order_.end(), [keys_in](int a, int b) { return keys_in[a] < keys_in[b]; });
    for (int k = 0; k < n; ++k) {
      keys_out[k] = keys_in[order_[k]];
      vals_out[k] = vals_in[order_[k]];
    }
  }

  void inclusive_scan(const int* in, int* out, int n) { std::inclusive_scan(in, in + n, out); }

  void post_copy(const void* src, std::size_t bytes) {
    staged_.assign(static_cast<const char*>(src), static_cast<const char*>(src) + bytes);
  }
  void wait_copy(void* dst) { std::memcpy(dst, staged_.data(), staged_.size()); }
  void sync() {}
  // Wall time of `body`, ms.
  template <class Body>
  double time_ms(Body&& body) {
    const auto t0 = std::chrono::steady_clock::now();
    body();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  std::size_t scratch_bytes() const { return order_.size() * sizeof(int); }
  std::string device_name() const;

 private:
  std::vector<int> order_;
  std::vector<char> staged_;
};

}  // namespace icedem::cpu
