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

// The legs' loads of one block (a pass that records them, with `sums` = 6 x legs > 0): the
// structure term adds each contact's fixed-point loads (physics::atomic_add_fixed) into the
// block's own sums in shared memory, and at the block's end its first threads add those to the
// pass's sums, one global atomic a sum and block instead of one a contact. The sums are
// integers, so the order of the additions leaves the loads' bits as they were.
struct BlockLoads {
  long long* pass_sums;  // the pass's (StructureView::load_sums)
  long long* shared;
  int sums;

  // Every thread of the block comes here (a barrier); `legs` then records into the block's sums.
  __device__ __forceinline__ static BlockLoads open(kernels::StructureView& legs, int sums, long long* shared) {
    const BlockLoads b{legs.load_sums, shared, legs.record ? sums : 0};
    for (int k = threadIdx.x; k < b.sums; k += blockDim.x) shared[k] = 0;
    if (b.sums) legs.load_sums = shared;
    __syncthreads();
    return b;
  }
  // Every thread of the block comes here (a barrier). The threads that add the block's sums
  // fence after them, where `fence` (the pass's own LegStep reads them after the last block).
  __device__ __forceinline__ void close(bool fence) const {
    if (!sums) return;
    __syncthreads();
    bool added = false;
    for (int k = threadIdx.x; k < sums; k += blockDim.x)
      if (shared[k] != 0) {
        atomicAdd(reinterpret_cast<unsigned long long*>(pass_sums + k), static_cast<unsigned long long>(shared[k]));
        added = true;
      }
    if (fence && added) __threadfence();
  }
};

// With `then.run`, the last block of the pass to finish runs the pass's own LegStep, once
// every block's leg loads are in their sums: the threads that wrote to the sums fence their
// writes before the block takes a ticket (all of the block's threads where they record
// straight into the pass's sums; only those that added the block's sums where the block kept
// its own, `shared` not null: BlockLoads::close), and the block that takes the last ticket
// fences again and reads the sums atomically (physics::atomic_take): the "last block" use of
// __threadfence in the CUDA C++ Programming Guide. The LegStep reads nothing else that the
// pass wrote. With `shared` (room for a LegStep::RigShare a leg), that block's threads take
// a leg each (LegStep::leg_part), then its first thread the rig (rig_part, the legs' shares
// added in leg order): the bits of LegStep's own loop, with the legs at once. Otherwise its
// first thread runs the LegStep. The tickets return to 0 for the next pass (the passes of one
// stream run in turn). Every thread of the block comes here: none may leave before.
__device__ __forceinline__ void then_after_every_block(const kernels::PendingLegStep& then, unsigned* tickets,
                                                       long long* shared) {
  if (!then.run) return;
  if (!shared) __threadfence();
  __syncthreads();
  __shared__ bool last;
  if (threadIdx.x == 0) last = atomicAdd(tickets, 1u) == gridDim.x - 1;
  __syncthreads();
  if (!last) return;
  const kernels::LegStep& step = then.leg;
  if (!shared) {
    if (threadIdx.x != 0) return;
    __threadfence();
    step(0);
    *tickets = 0;
    return;
  }
  using Share = kernels::LegStep::RigShare;
  Share* share = reinterpret_cast<Share*>(shared);
  const double steps = step.steps_with_this();  // read by all before the barrier below, then rig_part
  if (threadIdx.x < step.n_legs) __threadfence();
  for (int l = threadIdx.x; l < step.n_legs; l += blockDim.x) share[l] = step.leg_part(l, steps);
  __syncthreads();
  if (threadIdx.x != 0) return;
  Share sum{0, 0, 0, 0};
  for (int l = 0; l < step.n_legs; ++l) kernels::LegStep::add_share(sum, share[l]);
  step.rig_part(sum, steps);
  *tickets = 0;
}

// One thread a particle (operator(), the GPU form), then `then`. `sums`: 6 x legs where the
// block keeps its own leg loads (BlockLoads, in `sums` long longs of dynamic shared memory), 0
// where the structure term records into the pass's sums.
__global__ void __launch_bounds__(256, ICEDEM_PARTICLE_MIN_BLOCKS)
    particle_step_kernel(int n, kernels::ParticleStep f, kernels::PendingLegStep then, unsigned* tickets, int sums) {
  extern __shared__ long long block_loads[];
  kernels::StructureView legs = f.s;
  const BlockLoads b = BlockLoads::open(legs, sums, block_loads);
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) f.sums(i, f.kin(i), legs, kernels::ParticleStep::AddInTurn{}, true);
  b.close(then.run);
  then_after_every_block(then, tickets, b.sums > 0 ? block_loads : nullptr);
}

// Threads [tile x width, tile x width + width) compute particle `tile`; a block of 256
// threads holds whole tiles, so a tile never straddles a warp, and a tile past the last
// particle skips the work as one. Then `then`. `sums` as particle_step_kernel's.
__global__ void __launch_bounds__(256, ICEDEM_PARTICLE_MIN_BLOCKS)
    particle_lanes_kernel(int n, int width_log2, kernels::ParticleStep f, kernels::PendingLegStep then,
                          unsigned* tickets, int sums) {
  extern __shared__ long long block_loads[];
  kernels::StructureView legs = f.s;
  const BlockLoads b = BlockLoads::open(legs, sums, block_loads);
  const int tid = blockIdx.x * blockDim.x + threadIdx.x;
  const int i = tid >> width_log2;
  if (i < n) {
    const int width = 1 << width_log2;
    const int lane = threadIdx.x & (width - 1);
    const unsigned mask = width == 32 ? 0xffffffffu : ((1u << width) - 1u) << ((threadIdx.x & 31) & ~(width - 1));
    if (lane != 0) legs.record = 0;
    f.sums(i, f.kin(i), legs, AddOverLanes{lane, width, mask}, lane == 0);
  }
  b.close(then.run);
  then_after_every_block(then, tickets, b.sums > 0 ? block_loads : nullptr);
}

}  // namespace icedem::cuda
