#pragma once
// The fused particle step with a tile of `width` threads a particle (physics::SimParams::
// particle_lanes, a power of two up to a warp): the particle's items (its bonds, its contacts
// as the lower and as the higher particle, the bonds recomputed for it) are spread over the
// tile's lanes, item m on lane m % width, and every lane adds their shares in item order,
// taken from their lanes by shuffles, so the sums are those of one thread a particle
// (kernels::ParticleStep::sums). The terms of one evaluation each (legs, water, edge spring,
// body forces) are computed by every lane alike; only lane 0 records the legs' loads and
// writes the particle's force. A small state then keeps the card's SMs busy where one thread
// a particle would leave most of them idle (docs/performance.md, "Lanes a particle").
#include <cuda/atomic>

#include "sim/backend/kernels/integrate.h"

namespace icedem::cuda {

struct AddOverLanes {
  int lane, width;
  unsigned mask;  // the tile's lanes in the warp

  __device__ __forceinline__ float from(float v, int q) const { return __shfl_sync(mask, v, q, width); }
  template <class Item>
  __device__ __forceinline__ void operator()(int n, const Item& item, kernels::Vec3& f, kernels::Vec3& t,
                                             float& grow) const {
    for (int base = 0; base < n; base += width) {
      kernels::PartnerLoad s{{0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, 0.f};
      if (base + lane < n) s = item(base + lane);
      const int round = n - base < width ? n - base : width;
      for (int q = 0; q < round; ++q) {
        const kernels::PartnerLoad r{{from(s.force.x, q), from(s.force.y, q), from(s.force.z, q)},
                                     {from(s.torque.x, q), from(s.torque.y, q), from(s.torque.z, q)},
                                     from(s.crush, q)};
        kernels::add_partner_share(r, f, t, grow);
      }
    }
  }
};

// With `then.run`, the last block of the pass to finish runs the pass's own LegStep on one
// thread, once every block's leg loads are in their sums. Each block meets at a barrier, then
// its thread 0 fences (release, device scope) and takes a ticket; the block that takes the
// last ticket fences again (acquire) and reads the sums atomically (physics::atomic_take).
// The barrier orders the block's other threads' atomic adds before thread 0's release, the
// pattern of cooperative groups' grid sync (one fence a block, by its first thread); a
// release/acquire pair rather than __threadfence()'s sequentially consistent fence, which
// the GPU carries out as the costlier MEMBAR.SC (docs/performance.md, "The legs' tail in
// the fused pass"). The tickets return to 0 for the next pass (the passes of one stream run
// in turn). Every thread of the block comes here: none may leave before.
__device__ __forceinline__ void then_after_every_block(const kernels::PendingLegStep& then, unsigned* tickets) {
  if (!then.run) return;
  __syncthreads();
  __shared__ bool last;
  if (threadIdx.x == 0) {
    ::cuda::atomic_thread_fence(::cuda::memory_order_release, ::cuda::thread_scope_device);
    last = atomicAdd(tickets, 1u) == gridDim.x - 1;
  }
  __syncthreads();
  if (threadIdx.x != 0 || !last) return;
  ::cuda::atomic_thread_fence(::cuda::memory_order_acquire, ::cuda::thread_scope_device);
  then.leg(0);
  *tickets = 0;
}

// With `before.run`, the grid's last block is one more than the particles need: its first
// thread runs the last pass's LegStep (rigid legs only: it moves no leg that this pass's
// contacts read, and it takes the other half of the sums, which the last pass left), beside
// the particles rather than after them. It returns before any ticket (a pass with `before`
// has no `then`).
__device__ __forceinline__ bool ran_before(const kernels::PendingLegStep& before) {
  if (!before.run || blockIdx.x != gridDim.x - 1) return false;
  if (threadIdx.x == 0) before.leg(0);
  return true;
}

// One thread a particle (operator(), the GPU form), then `then`.
__global__ void __launch_bounds__(256, ICEDEM_PARTICLE_MIN_BLOCKS)
    particle_step_kernel(int n, kernels::ParticleStep f, kernels::PendingLegStep then, kernels::PendingLegStep before,
                         unsigned* tickets) {
  if (ran_before(before)) return;
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) f(i);
  then_after_every_block(then, tickets);
}

// Threads [tile x width, tile x width + width) compute particle `tile`; a block of 256
// threads holds whole tiles, so a tile never straddles a warp, and a tile past the last
// particle skips the work as one. Then `then`.
__global__ void __launch_bounds__(256, ICEDEM_PARTICLE_MIN_BLOCKS)
    particle_lanes_kernel(int n, int width_log2, kernels::ParticleStep f, kernels::PendingLegStep then,
                          kernels::PendingLegStep before, unsigned* tickets) {
  if (ran_before(before)) return;
  const int tid = blockIdx.x * blockDim.x + threadIdx.x;
  const int i = tid >> width_log2;
  if (i < n) {
    const int width = 1 << width_log2;
    const int lane = threadIdx.x & (width - 1);
    const unsigned mask = width == 32 ? 0xffffffffu : ((1u << width) - 1u) << ((threadIdx.x & 31) & ~(width - 1));
    kernels::StructureView legs = f.s;
    if (lane != 0) legs.record = 0;
    f.sums(i, f.kin(i), legs, AddOverLanes{lane, width, mask}, lane == 0);
  }
  then_after_every_block(then, tickets);
}

}  // namespace icedem::cuda
