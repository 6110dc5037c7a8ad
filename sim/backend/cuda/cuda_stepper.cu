// Execution policy of the cuda backend (kernel launches of the shared functors, CUB sort
// and scan, pinned staging for the status word) and the StepperCore instance built on it.
#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>

#include <algorithm>
#include <string>

// Blocks of 256 threads that an SM must hold at once: the fused particle step is capped at
// 128 registers (two blocks) so that enough warps hide its memory latency.
#ifndef ICEDEM_PARTICLE_MIN_BLOCKS
#define ICEDEM_PARTICLE_MIN_BLOCKS 2
#endif

#include "sim/backend/cuda/device_buffer.cuh"
#include "sim/backend/cuda/particle_lanes.cuh"
#include "sim/backend/stepper_core.h"

namespace icedem::cuda {

// A thread an item (the particle step has kernels of its own: particle_lanes.cuh).
template <class F>
__global__ void __launch_bounds__(256, 1) for_each_kernel(int n, F f) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) f(i);
}

struct Exec {
  template <class T>
  using Buffer = DeviceBuffer<T>;
  static constexpr Backend kBackend = Backend::kCuda;
  static constexpr int kBlock = 256;  // threads per block, as the paper

  Exec() {
    ICEDEM_CUDA_CHECK(cudaGetDevice(&device_));
    ICEDEM_CUDA_CHECK(cudaMallocHost(&staging_, kStaging));
    ICEDEM_CUDA_CHECK(cudaEventCreateWithFlags(&copied_, cudaEventDisableTiming));
    ICEDEM_CUDA_CHECK(cudaEventCreate(&t0_));
    ICEDEM_CUDA_CHECK(cudaEventCreate(&t1_));
    tickets_.resize(1);
    tickets_.zero();
  }
  Exec(const Exec&) = delete;
  Exec& operator=(const Exec&) = delete;
  ~Exec() {
    cudaEventDestroy(copied_);
    cudaEventDestroy(t0_);
    cudaEventDestroy(t1_);
    cudaFreeHost(staging_);
  }

  template <class F>
  void for_each(int n, const F& f) {
    kernels::check_functor<F>();
    if (n <= 0) return;
    for_each_kernel<<<(n + kBlock - 1) / kBlock, kBlock>>>(n, f);
    ICEDEM_CUDA_CHECK(cudaGetLastError());
  }

  // A thread an item: the functor's operator() (its GPU form; the CPU runs its block form).
  template <class F>
  void for_each_block(int n, const F& f) {
    for_each(n, f);
  }
  // The particle step with `lanes` threads a particle (particle_lanes.cuh; 1: operator()),
  // `before` (the last pass's LegStep) on one more block beside the particles' blocks, and
  // `then` (the pass's own LegStep, where it runs one) by the last block to finish. A pass
  // takes one of the two at most (the stepper's compute_forces): the block of `before` takes
  // no ticket.
  void for_each_lanes(int n, int lanes, const kernels::ParticleStep& f, const kernels::PendingLegStep& then = {},
                      const kernels::PendingLegStep& before = {}) {
    kernels::check_functor<kernels::ParticleStep>();
    if (before.run && (then.run || n <= 0)) {
      for_each(1, before.leg);
      for_each_lanes(n, lanes, f, then);
      return;
    }
    if (n <= 0) {
      if (then.run) for_each(1, then.leg);
      return;
    }
    int log2 = 0;
    while ((1 << log2) < lanes) ++log2;
    const long long threads = static_cast<long long>(n) << log2;
    const unsigned blocks = static_cast<unsigned>((threads + kBlock - 1) / kBlock) + (before.run ? 1u : 0u);
    if (log2 == 0)
      particle_step_kernel<<<blocks, kBlock>>>(n, f, then, before, tickets_.data());
    else
      particle_lanes_kernel<<<blocks, kBlock>>>(n, log2, f, then, before, tickets_.data());
    ICEDEM_CUDA_CHECK(cudaGetLastError());
  }

  void sort_pairs(const unsigned* keys_in, unsigned* keys_out, const int* vals_in, int* vals_out, int n, int key_bits) {
    std::size_t need = 0;
    ICEDEM_CUDA_CHECK(
        cub::DeviceRadixSort::SortPairs(nullptr, need, keys_in, keys_out, vals_in, vals_out, n, 0, key_bits));
    reserve(need);
    ICEDEM_CUDA_CHECK(
        cub::DeviceRadixSort::SortPairs(temp_.data(), need, keys_in, keys_out, vals_in, vals_out, n, 0, key_bits));
  }

  void inclusive_scan(const int* in, int* out, int n) {
    std::size_t need = 0;
    ICEDEM_CUDA_CHECK(cub::DeviceScan::InclusiveSum(nullptr, need, in, out, n));
    reserve(need);
    ICEDEM_CUDA_CHECK(cub::DeviceScan::InclusiveSum(temp_.data(), need, in, out, n));
  }

  void post_copy(const void* src, std::size_t bytes) {
    if (bytes > kStaging) throw std::logic_error("status copy larger than its staging buffer");
    bytes_ = bytes;
    ICEDEM_CUDA_CHECK(cudaMemcpyAsync(staging_, src, bytes, cudaMemcpyDeviceToHost));
    ICEDEM_CUDA_CHECK(cudaEventRecord(copied_));
  }
  void wait_copy(void* dst) {
    ICEDEM_CUDA_CHECK(cudaEventSynchronize(copied_));
    std::memcpy(dst, staging_, bytes_);
  }
  void sync() { ICEDEM_CUDA_CHECK(cudaDeviceSynchronize()); }
  // Device time of the work `body` enqueues, ms (events around it, then a wait).
  template <class Body>
  double time_ms(Body&& body) {
    ICEDEM_CUDA_CHECK(cudaEventRecord(t0_));
    body();
    ICEDEM_CUDA_CHECK(cudaEventRecord(t1_));
    ICEDEM_CUDA_CHECK(cudaEventSynchronize(t1_));
    float ms = 0.f;
    ICEDEM_CUDA_CHECK(cudaEventElapsedTime(&ms, t0_, t1_));
    return ms;
  }
  std::size_t scratch_bytes() const { return temp_.bytes(); }
  std::string device_name() const { return cuda::device_name(device_); }

 private:
  void reserve(std::size_t bytes) {
    if (temp_.size() < bytes) temp_.resize(bytes + bytes / 4);
  }
  static constexpr std::size_t kStaging = 256;
  int device_ = 0;
  void* staging_ = nullptr;
  std::size_t bytes_ = 0;
  cudaEvent_t copied_{}, t0_{}, t1_{};
  DeviceBuffer<unsigned char> temp_;
  DeviceBuffer<unsigned> tickets_;  // blocks of the force pass done (particle_lanes.cuh, then_after_every_block)
};

int device_count() {
  int n = 0;
  if (cudaGetDeviceCount(&n) != cudaSuccess) {
    cudaGetLastError();
    return 0;
  }
  return n;
}

bool memory_info(std::size_t& f, std::size_t& t) { return cudaMemGetInfo(&f, &t) == cudaSuccess; }

double copy_bandwidth() {
  // 1 GiB device-to-device copies, best of 5 (read + write bytes).
  const std::size_t bytes = std::size_t{1} << 30;
  DeviceBuffer<unsigned char> a, b;
  a.resize(bytes);
  b.resize(bytes);
  a.zero();
  cudaEvent_t e0, e1;
  ICEDEM_CUDA_CHECK(cudaEventCreate(&e0));
  ICEDEM_CUDA_CHECK(cudaEventCreate(&e1));
  float best = 1e30f;
  for (int rep = 0; rep < 6; ++rep) {
    ICEDEM_CUDA_CHECK(cudaEventRecord(e0));
    ICEDEM_CUDA_CHECK(cudaMemcpyAsync(b.data(), a.data(), bytes, cudaMemcpyDeviceToDevice));
    ICEDEM_CUDA_CHECK(cudaEventRecord(e1));
    ICEDEM_CUDA_CHECK(cudaEventSynchronize(e1));
    float ms = 0;
    ICEDEM_CUDA_CHECK(cudaEventElapsedTime(&ms, e0, e1));
    if (rep > 0) best = std::min(best, ms);
  }
  cudaEventDestroy(e0);
  cudaEventDestroy(e1);
  return 2.0 * bytes / (best * 1e-3);
}

std::string device_name(int dev) {
  cudaDeviceProp prop{};
  ICEDEM_CUDA_CHECK(cudaGetDeviceProperties(&prop, dev));
  return prop.name;
}

std::unique_ptr<Stepper> make_stepper(const HostState& s, const physics::SimParams& p, const StepperOptions& o) {
  return std::make_unique<StepperCore<Exec>>(s, params_on(Backend::kCuda, p, s.size()), o);
}

}  // namespace icedem::cuda
