#pragma once
// Byte estimates of the backends, all derived from the table of sim/core/fields.h: the memory
// a stepper holds for given sizes (`icedem info`, the memory check before a run, `bench`), and
// the unique bytes one particle-step moves (bench's roofline).
#include <cstddef>

#include "sim/backend/stepper.h"
#include "sim/core/host_state.h"
#include "sim/core/structure.h"
#include "sim/physics/params.h"

namespace icedem {

// Bytes of device memory a stepper holds with these sizes (before the analysis and render
// buffers, which are made on first use, and the backend's sort scratch).
std::size_t estimate_device_bytes(const DeviceSizes& z);

// The sizes a run of this state starts with, its list at two slots a particle (room for the
// contacts of broken ice; the list grows beyond it as needed). The member buckets are left out.
DeviceSizes expected_sizes(std::size_t particles, std::size_t bonds, const physics::SimParams& p, const Structure& st);

// Unique bytes moved per particle-step (the rows' rw counts): the particle arrays (the kick,
// drift, force pass, gather and every 10th step's check), the bonds and the list slots. With
// recomputed shares, the higher particle's second reads of a bond (its state, rest length,
// strength and status, read by the owner in the same pass) are taken to come from the cache.
struct StepTraffic {
  double particles = 0, bonds = 0, slots = 0, total = 0;
};
// With fused_kick (and recomputed shares) a step is the force pass alone (fields::kFusedTraffic).
StepTraffic step_traffic(double bonds_per_particle, double slots_per_particle,
                         physics::BondShares shares = physics::kSharesGathered, bool fused_kick = false);

}  // namespace icedem
