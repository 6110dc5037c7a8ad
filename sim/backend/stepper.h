#pragma once
// The interface between a run and a backend. A Stepper owns the particle and bond data on
// its device and advances it; everything else (scenes, loads, output) talks to it here.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sim/core/host_state.h"
#include "sim/core/structure.h"
#include "sim/physics/params.h"
#include "sim/render_contract.h"

namespace icedem {

enum class Backend { kAuto, kCpu, kCuda };

Backend parse_backend(const std::string& name);  // "auto" | "cpu" | "cuda"
std::string backend_name(Backend b);

// From this many particles on, "auto" takes recomputed shares on CUDA; below it, gathered ones.
// Measured on the H100 with both modes in one run (docs/performance.md, "Checks at cb43967"):
// gathered ran 1.04 times faster on sheets of 8.5e4 and 9.9e4 particles and 1.23-1.26 times
// on JZ20-2 (85,056) and the quickstart (3,420), recomputed 1.08 times on the truss scene
// (331,585) and 1.13 times on 1.6e7; the threshold lies between the largest gathered case and
// the smallest recomputed one.
inline constexpr std::size_t kRecomputedSharesFromParticles = 200000;
// The mode of the bond shares a backend runs for a state of `particles` particles
// (physics::kSharesAuto: gathered on the CPU; on CUDA recomputed from
// kRecomputedSharesFromParticles on, gathered below; kAuto stands for the CUDA backend, whose
// memory the estimates are of).
physics::BondShares bond_shares_on(Backend b, physics::BondShares s, std::size_t particles);
// "auto"'s CUDA threads a particle (physics::SimParams::particle_lanes): the widest power of
// two up to kAutoParticleLanesMax that keeps particles x lanes within kAutoParticleLaneThreads.
// Both from the widths timed side by side (docs/performance.md, "Lanes a particle", H200,
// 2026-12-24): the quickstart (3,420) runs fastest at 8 lanes (1.96-2.00 times one lane; 16
// within 3% of 8, 32 slower), JZ20-2 (85,056) and the 99,199-particle sheet at 2 (1.14-1.18
// times; 4 and 8 slower), the rigs (331,585) at one (2 lanes 0.88 times). 2^18 threads puts
// the step from 2 lanes to 1 at 131,072 particles, between the fastest 2 and the fastest 1.
inline constexpr std::size_t kAutoParticleLaneThreads = 262144;
inline constexpr int kAutoParticleLanesMax = 8;
// The width a backend runs (1 on the CPU, whose block form takes no lanes).
int particle_lanes_on(Backend b, int lanes, std::size_t particles);
// The parameters with that mode and width.
physics::SimParams params_on(Backend b, physics::SimParams p, std::size_t particles);

// A run stopped by the physics (non-finite state, blow-up, neighbour overflow).
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Steps and list builds so far (the stepper's own count; list_stats() reports them).
struct StepperCounters {
  std::int64_t steps = 0;
  std::int64_t rebuilds = 0;
  std::int64_t timed_rebuilds = 0;  // the builds of this stepper's steps (not those before a resume)
  double rebuild_ms = 0;            // their time (device time on CUDA), ms
};

// The loads on one leg over a load interval, every step of it counted on the device: force on
// the leg (N) and its moment about the structure's reference point (N m) at the sample's step,
// the leg's displacement (compliant legs), and over the interval's steps the mean, the largest
// and the smallest value of each component and the largest horizontal force.
struct LegLoad {
  physics::Vec3 force, moment, offset;
  physics::Vec3 mean_force, mean_moment;
  physics::Vec3 max_force, max_moment, min_force, min_moment;
  double max_horizontal = 0;
};
// The rig over the same interval: mean and largest base shear (N) and overturning moment
// (N m) of its steps (magnitudes of the legs' summed horizontal forces and moments).
struct RigLoad {
  double mean_shear = 0, max_shear = 0, mean_overturning = 0, max_overturning = 0;
};
// One sample per load interval, taken at the interval's last step; `steps` steps made it.
struct LoadSample {
  double time;
  std::vector<LegLoad> legs;
  RigLoad rig{};
  int steps = 1;
};

// The particle that moved fastest after the ramp, as the status check that found it saw it
// (kernels::ReadFastest): where it was, how it moved, how crushed and how bonded it was.
// particle < 0: none yet.
struct FastestParticle {
  double time = 0;           // simulated time of the check, s
  physics::Vec3 x{0, 0, 0};  // m
  physics::Vec3 v{0, 0, 0};  // m/s
  double crushed_depth = 0;  // m
  int particle = -1;
  int bonds = 0, intact_bonds = 0;  // its bonds at the start, those not broken at the check
  int unused = 0;                   // no padding: the checkpoint stores the bytes
};
static_assert(sizeof(FastestParticle) == 80, "FastestParticle has no padding");

struct StepperSnapshot {
  HostState state;
  std::vector<physics::Vec3f> x_ref;
  std::vector<physics::Vec3> leg_offset, leg_velocity;
  std::vector<double> leg_interval;                       // the load interval so far (sim/core/fields.h's layout)
  std::vector<int> s_jgi, l_p, l_n, rev_start, rev_slot;  // the list's used slots only
  std::vector<physics::Vec3f> spring;
  std::int64_t steps = 0, rebuilds = 0;
  std::int64_t check_step = 0;
  int check_pending = 0;
  int kick_pending = 0;  // state.v is the half-step velocity (the second half kick is due)
  int status[8] = {0, 0, -1, 0, 0, 0, 0, 0};
  std::uint64_t fastest_key = 0;   // StepStatus::fastest_after_ramp
  std::uint64_t fastest_read = 0;  // StepStatus::fastest_read: the key of the reading below
  FastestParticle fastest;         // the fastest particle's reading
  physics::Vec3 drive{0, 0, 0}, current{0, 0, 0};
  physics::Vec3 anchor_shift{0, 0, 0};  // how far the far-field ice (the edge springs' anchors) has drifted, m
};

// Sizes of the pair data: bonds, neighbour-list slots used at the last build and allocated, list builds and steps so
// far. (The list itself, the unbonded pairs (L_p, L_n) of Table 1, is in snapshot().)
struct ListStats {
  int bonds = 0;
  int list_slots = 0;
  std::size_t list_capacity = 0;
  std::int64_t rebuilds = 0, steps = 0;
  std::int64_t timed_rebuilds = 0;  // rebuilds during this stepper's steps, and their time
  double rebuild_ms = 0;
};

// Wall time of the parts of one step, ms (Stepper::profile). The fused particle step is
// split by difference: bonds_ms is its time with bonds minus its time without, and so on;
// water_kick_ms is the step with bonds, contacts and legs all off (water, edge springs,
// gravity, damping, second half kick).
struct PhaseTimes {
  double kick_drift_ms = 0, particle_step_ms = 0, bonds_ms = 0, contacts_ms = 0, structure_ms = 0, water_kick_ms = 0,
         check_ms = 0, neighbor_build_ms = 0, render_pack_ms = 0;
  double load_record_ms = 0;  // summing the step's leg loads into the load interval (every step)
};

// Jamming between legs at one instant, counted on the device: floes (connected components of
// unbroken bonds) touching two or more legs at once, and the ice whose centre lies in the
// plan-view zone between the legs (JamZone: the convex hull of the leg axes).
struct JamStats {
  double time = 0;
  int floes_on_legs = 0;        // floes touching >= 2 legs
  long long jam_particles = 0;  // particles of those floes
  long long largest_jam = 0;    // particles of the largest of them
  long long zone_particles = 0;
  long long zone_broken = 0;  // zone particles with at least one broken bond
};

// Render data written by Stepper::pack_render into buffers on the stepper's device (host memory
// for cpu, device memory for cuda: a CUDA-GL interop mapping or a scratch buffer); the layout
// and codes are sim/render_contract.h's.
struct RenderPack {
  float* pos_radius;
  float* key;
  float* bond_state;
  physics::Vec3 origin;
  render_contract::ColorMode mode;
  float frame;
};

// How many elements of each kind a stepper holds (sim/core/fields.h's `Per`), for the byte
// estimates of sim/backend/device_memory.h.
// The run's extremes so far, from the status checks (every few steps, every particle): the
// largest particle speed (m/s), the same once the drive's ramp has ended, and the largest
// height of a particle centre above the waterline (m). They survive checkpoints.
struct Extremes {
  double max_speed = 0, max_speed_after_ramp = 0, max_height = 0;
  FastestParticle fastest;
};

struct DeviceSizes {
  std::size_t particles = 0, bonds = 0, slots = 0, cells = 0, legs = 0, members = 0, buckets = 0, bucket_entries = 0;
  std::size_t scratch_bytes = 0;  // the backend's own sort and scan scratch (no row of the table)
  physics::BondShares bond_shares = physics::kSharesGathered;
  bool fused_kick = false;  // physics::SimParams::fused_kick (held only with recomputed shares)
};

struct StepperOptions {
  Structure structure;                      // legs; none by default
  int sample_every = 0;                     // steps between load samples (0: no sampling)
  const StepperSnapshot* resume = nullptr;  // continue from this state instead of the HostState
};

class Stepper {
 public:
  virtual ~Stepper() = default;
  // Advances n steps. Throws SimulationError naming the step and particle on a blow-up.
  virtual void step(int n) = 0;
  // Waits until the device has finished every step launched (no copy back).
  virtual void finish() = 0;
  // Copies particle state, forces and bond states back into `s` (sizes must match).
  virtual void download(HostState& s) = 0;
  virtual const physics::SimParams& params() const = 0;
  virtual std::string device_name() const = 0;
  virtual Backend backend() const = 0;
  // The complete state for a checkpoint (load samples must have been taken first).
  virtual StepperSnapshot snapshot() = 0;
  virtual void pack_render(const RenderPack& r) = 0;
  // Floe of each particle, computed on the device: the smallest particle index of its
  // connected component of unbroken bonds.
  virtual std::vector<int> floe_labels() = 0;
  // The same, into host arrays (the upload path): pos_radius 4 n, key n, bond_state nbonds;
  // bond_state keeps its values between calls (it remembers when bonds broke).
  virtual void pack_render_host(std::vector<float>& pos_radius, std::vector<float>& key, std::vector<float>& bond_state,
                                physics::Vec3 origin, render_contract::ColorMode mode, float frame) = 0;
  // Load samples taken since the last call (oldest first).
  virtual std::vector<LoadSample> take_load_samples() = 0;
  virtual void set_drive_velocity(physics::Vec3 v) = 0;
  virtual void set_current(physics::Vec3 u) = 0;
  virtual double time() const = 0;  // simulated time, s
  virtual std::size_t broken_bonds() = 0;
  // Bytes of device memory held, for `icedem info` and the benchmark.
  virtual std::size_t device_bytes() const = 0;
  virtual DeviceSizes device_sizes() const = 0;
  virtual ListStats list_stats() const = 0;
  virtual Extremes extremes() = 0;
  // Jamming counts now; zone corners (x, y) counter-clockwise, at most 8 (none: no zone);
  // a particle within `reach` of a member touches it.
  virtual JamStats jam_stats(const std::vector<std::pair<double, double>>& zone, double reach) = 0;
  // Times each part of the step over `steps` repetitions (benchmark only: the state is
  // advanced with parts switched off, so a run must not continue afterwards).
  virtual PhaseTimes profile(int steps) = 0;
};

bool cuda_available();  // built with CUDA and a device present
// Measured copy bandwidth of the backend's memory (read + write bytes per second of a
// large device-to-device or host memcpy).
double copy_bandwidth(Backend b);
// Free and total memory of the current CUDA device; false when there is none.
bool cuda_memory(std::size_t& free_bytes, std::size_t& total_bytes);
std::string cuda_unavailable_reason();

// Throws std::runtime_error if the backend cannot run here (never falls back silently).
std::unique_ptr<Stepper> make_stepper(Backend b, const HostState& s, const physics::SimParams& p,
                                      const StepperOptions& o = {});

namespace cpu {
std::unique_ptr<Stepper> make_stepper(const HostState& s, const physics::SimParams& p, const StepperOptions& o);
}
namespace cuda {
std::unique_ptr<Stepper> make_stepper(const HostState& s, const physics::SimParams& p, const StepperOptions& o);
int device_count();
std::string device_name(int dev);
bool memory_info(std::size_t& free_bytes, std::size_t& total_bytes);
double copy_bandwidth();
}  // namespace cuda
namespace cpu {
double copy_bandwidth();
}

}  // namespace icedem
