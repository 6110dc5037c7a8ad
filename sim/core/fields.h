#pragma once
// The one table of icedem's data: every array a stepper holds, per particle, per bond, per
// neighbour-list slot, per grid cell, per leg and per leg member, with its element type, the
// copies held on the device, what it takes part in, and how many times one step reads or
// writes it (bench's traffic model, docs/performance.md "Roofline").
//
// Generated from it: HostState's members and their defaults, the stepper's particle buffers
// with their upload, download and size checks, the snapshot's particle fields, the
// checkpoint's layout, pack/unpack of whole particles (sim/backend/migration.h), and every
// byte estimate (sim/backend/device_memory.h: `info`, `bench`, the memory check).
// A new per-particle field is one row of ICEDEM_PARTICLE_FIELDS plus its physics.
#include <cstddef>
#include <cstdint>

#include "sim/physics/bond_law.h"
#include "sim/physics/compliant_leg.h"
#include "sim/physics/particle_flags.h"
#include "sim/physics/structure_contact.h"
#include "sim/physics/vec.h"

namespace icedem::fields {

// What a field takes part in.
enum Use : unsigned {
  kHost = 1,      // a HostState array: uploaded at set-up, filled by download
  kSnapshot = 2,  // in StepperSnapshot, and so in checkpoints
  kVtk = 4,       // written to VTK snapshots
  kRender = 8,    // read by render packing
  kMigrate = 16,  // travels with its particle (pack/unpack)
  kScratch = 32,  // rebuilt by the stepper, never saved
};

// What a field has one element of.
enum Per : int {
  kPerParticle,
  kPerBond,
  kPerSlot,  // neighbour-list slot (an unbonded contact)
  kPerCell,  // search-grid cell
  kPerLeg,
  kPerLegAndRig,  // one per leg and one for the rig (none without legs)
  kPerMember,
  kPerBucket,       // leg-member bucket cell
  kPerBucketEntry,  // member reference in a bucket
  kPerSampleSlot,   // load sample held on the device, per leg and the rig (none without legs)
  kOnce,
};

// Which modes of the bonds' shares (physics::BondShares) hold a row.
enum Shares : unsigned { kGathered = 1, kRecomputed = 2, kEitherShares = 3 };

struct Row {
  const char* name;
  Per per;
  std::size_t bytes;  // of one element
  int width;          // elements per item (a bond state: 8 floats)
  int copies;         // buffers held on the device (double-buffered: 2)
  int extra;          // elements beyond width x count in each buffer (the closing entry of a CSR row start)
  unsigned use;
  double rw;  // reads + writes of each element of one buffer per step (every 10th step: 0.1; a row
              // read only for the few particles a flag marks, such as the edge band's: 0)
  const char* doc;
  unsigned shares = kEitherShares;  // the modes that hold it (a buffer whose use differs has a row for each)
};

// The HostState particle arrays: name, element type, default of a new particle, use, rw.
// Order is the checkpoint's order.
#define ICEDEM_PARTICLE_FIELDS(X)                                                                                  \
  X(x, physics::Vec3, (physics::Vec3{0, 0, 0}),                                                                    \
    fields::kHost | fields::kSnapshot | fields::kVtk | fields::kRender | fields::kMigrate, 3.1, "position, m")     \
  X(v, physics::Vec3, (physics::Vec3{0, 0, 0}),                                                                    \
    fields::kHost | fields::kSnapshot | fields::kVtk | fields::kRender | fields::kMigrate, 3.1, "velocity, m/s")   \
  X(w, physics::Vec3, (physics::Vec3{0, 0, 0}), fields::kHost | fields::kSnapshot | fields::kMigrate, 3.1,         \
    "angular velocity, 1/s")                                                                                       \
  X(f_ext, physics::Vec3, (physics::Vec3{0, 0, 0}), fields::kHost | fields::kSnapshot | fields::kMigrate, 0,       \
    "external force, N (read only where kParticleLoaded is set: none in a scene)")                                 \
  X(flags, std::uint8_t, (physics::kParticleFree), fields::kHost | fields::kSnapshot | fields::kMigrate, 2,        \
    "ParticleFlag bits (read by the kick and the force pass)")                                                     \
  X(slab_lo, float, (0.f), fields::kHost | fields::kSnapshot | fields::kMigrate, 1,                                \
    "plate buoyancy slab below the centre, m")                                                                     \
  X(slab_hi, float, (0.f), fields::kHost | fields::kSnapshot | fields::kMigrate, 1,                                \
    "plate buoyancy slab above the centre, m")                                                                     \
  X(anchor, physics::Vec3, (physics::Vec3{0, 0, 0}), fields::kHost | fields::kSnapshot | fields::kMigrate, 0,      \
    "far-field edge spring anchor, m (read only where kParticleEdgeSpring is set: the sheet's edge band)")         \
  X(edge_normal, physics::Vec3f, (physics::Vec3f{0.f, 0.f, 0.f}),                                                  \
    fields::kHost | fields::kSnapshot | fields::kMigrate, 0,                                                       \
    "outward edge normal scaled by the particle's share of its band's stiffness, zero when none (read as anchor)") \
  X(crush, float, (0.f), fields::kHost | fields::kSnapshot | fields::kMigrate, 1,                                  \
    "crushed depth, m: the particle's contacts act on the overlap beyond it (docs/model.md, Crushing)")            \
  X(crush_step, float, (0.f), fields::kHost | fields::kSnapshot | fields::kMigrate, 1,                             \
    "the crushing the last force pass asked of the particle, m; added to crush and zeroed at the next kick "       \
    "(read by the kick; written only where ice crushes)")                                                          \
  X(force, physics::Vec3, (physics::Vec3{0, 0, 0}), fields::kHost | fields::kSnapshot | fields::kMigrate, 2,       \
    "total force, N (the bond shares of the higher particle added by the next kick)")                              \
  X(torque, physics::Vec3, (physics::Vec3{0, 0, 0}), fields::kHost | fields::kSnapshot | fields::kMigrate, 2,      \
    "total torque, N m")

// The bond state's single-precision fields as the device holds them, one array each
// (BondView::load/store); their order is the device layout.
#define ICEDEM_BOND_STATE_FLOATS(X) X(shear.x) X(shear.y) X(shear.z) X(bend.x) X(bend.y) X(bend.z) X(twist) X(r_max)

#define ICEDEM_COUNT_ONE(...) +1
inline constexpr int kBondStateFloats = 0 ICEDEM_BOND_STATE_FLOATS(ICEDEM_COUNT_ONE);
inline constexpr int kPartnerFloats = 7;   // force (3), torque (3) and crushing (1) for a bond's other particle
inline constexpr int kSampleSlots = 4096;  // load samples held on the device before the host takes them
// A load sample: one row per leg, then the rig's row. A leg's row: its force and moment at the
// sample's step (6), its offset (3), then over the interval's steps the means (6), maxima (6)
// and minima (6) of the six components and the largest horizontal force (1). The rig's row:
// base shear mean and max, overturning moment mean and max, the interval's step count.
inline constexpr int kSampleNow = 0, kSampleOffset = 6, kSampleMean = 9, kSampleMax = 15, kSampleMin = 21,
                     kSampleMaxHorizontal = 27, kLegSampleDoubles = 28;
inline constexpr int kSampleRigShearMean = 0, kSampleRigShearMax = 1, kSampleRigOverturningMean = 2,
                     kSampleRigOverturningMax = 3, kSampleRigSteps = 4;
// The running load interval, one row per leg (sums, maxima, minima, largest horizontal force)
// and the rig's row (shear sum and max, overturning sum and max, steps so far).
inline constexpr int kIntervalSum = 0, kIntervalMax = 6, kIntervalMin = 12, kIntervalMaxHorizontal = 18,
                     kLegIntervalDoubles = 19;
inline constexpr int kRigShearSum = 0, kRigShearMax = 1, kRigOverturningSum = 2, kRigOverturningMax = 3, kRigSteps = 4;

#define ICEDEM_FIELD_ROW(name, T, init, use, rw, doc) Row{#name, kPerParticle, sizeof(T), 1, 1, 0, use, rw, doc},

// Every array on the device. The stepper's device_bytes() equals the sum of these rows over
// its sizes (a test holds it to that), so a buffer without a row cannot be added unnoticed.
inline constexpr Row kRows[] = {
    ICEDEM_PARTICLE_FIELDS(ICEDEM_FIELD_ROW)
    // particles, device only
    Row{"x_ref", kPerParticle, sizeof(physics::Vec3f), 1, 1, 0, kSnapshot | kMigrate, 0.1,
        "position at the last list build"},
    Row{"own_start", kPerParticle, sizeof(int), 1, 1, 1, kScratch, 1, "start of the bonds a particle owns"},
    Row{"in_start", kPerParticle, sizeof(int), 1, 1, 1, kScratch, 1, "start of its incoming-bond row"},
    Row{"cell_key", kPerParticle, sizeof(unsigned), 1, 2, 0, kScratch, 0, "cell index, unsorted and sorted"},
    Row{"cell_id", kPerParticle, sizeof(int), 1, 2, 0, kScratch, 0, "particle id, unsorted and sorted"},
    Row{"n_jgi", kPerParticle, sizeof(int), 1, 1, 0, kScratch, 0, "count of neighbours j > i"},
    Row{"s_jgi", kPerParticle, sizeof(int), 1, 2, 1, kSnapshot, 1, "prefix sum of n_jgi (eq. 2), current and next"},
    Row{"rev_count", kPerParticle, sizeof(int), 1, 1, 0, kScratch, 0, "slots where the particle is L_n"},
    Row{"rev_start", kPerParticle, sizeof(int), 1, 1, 1, kSnapshot, 1, "start of its reverse row"},
    Row{"rev_cursor", kPerParticle, sizeof(int), 1, 1, 0, kScratch, 0, "fill cursor of its reverse row"},
    // bonds
    Row{"bond_i", kPerBond, sizeof(int), 1, 1, 0, kHost | kSnapshot | kVtk | kMigrate, 0, "lower particle", kGathered},
    Row{"bond_i", kPerBond, sizeof(int), 1, 1, 0, kHost | kSnapshot | kVtk | kMigrate, 1,
        "lower particle (read by the higher, which computes the bond again)", kRecomputed},
    Row{"bond_j", kPerBond, sizeof(int), 1, 1, 0, kHost | kSnapshot | kVtk | kMigrate, 1, "higher particle"},
    Row{"bond_rest", kPerBond, sizeof(double), 1, 1, 0, kHost | kSnapshot | kMigrate, 1, "rest length L0, m"},
    Row{"bond_strength", kPerBond, sizeof(float), 1, 1, 0, kHost | kMigrate, 1,
        "strengths over the ice's (freeze bonds)"},
    Row{"bond_state", kPerBond, sizeof(float), kBondStateFloats, 1, 0, kHost | kSnapshot | kVtk | kRender | kMigrate, 2,
        "eq. (1) history: shear, bend, twist, peak ratio (read and written in place, or read here and written "
        "to the next buffer)"},
    Row{"bond_state_next", kPerBond, sizeof(float), kBondStateFloats, 1, 0, kScratch, 0,
        "the history the force pass writes, current after it (bond_state's traffic counts it)", kRecomputed},
    Row{"bond_status", kPerBond, sizeof(unsigned char), 1, 1, 0, kHost | kSnapshot | kVtk | kRender | kMigrate, 2,
        "intact, softening or broken"},
    Row{"bond_status_next", kPerBond, sizeof(unsigned char), 1, 1, 0, kScratch, 0, "as bond_state_next", kRecomputed},
    Row{"bond_partner", kPerBond, sizeof(float), kPartnerFloats, 1, 0, kScratch, 2, "share of the other particle",
        kGathered},
    Row{"in_bond", kPerBond, sizeof(int), 1, 1, 0, kScratch, 1, "incoming-bond rows"},
    // neighbour-list slots
    Row{"l_p", kPerSlot, sizeof(int), 1, 1, 0, kSnapshot | kMigrate, 1, "L_p (Table 1)"},
    Row{"l_n", kPerSlot, sizeof(int), 1, 2, 0, kSnapshot | kMigrate, 1, "L_n (Table 1), current and previous"},
    Row{"spring", kPerSlot, sizeof(physics::Vec3f), 1, 2, 0, kSnapshot | kMigrate, 2, "tangential contact history"},
    Row{"rev_slot", kPerSlot, sizeof(int), 1, 1, 0, kSnapshot, 1, "reverse rows"},
    // search grid
    Row{"cell_start", kPerCell, sizeof(int), 1, 1, 0, kScratch, 0, "I_p^min (Fig. 7b)"},
    Row{"cell_end", kPerCell, sizeof(int), 1, 1, 0, kScratch, 0, "I_p^max + 1"},
    // legs
    Row{"leg_offset", kPerLeg, sizeof(physics::Vec3), 1, 1, 0, kSnapshot, 0, "compliant leg displacement, m"},
    Row{"leg_velocity", kPerLeg, sizeof(physics::Vec3), 1, 1, 0, kSnapshot, 0, "compliant leg velocity, m/s"},
    Row{"leg_dynamics", kPerLeg, sizeof(physics::LegDynamics), 1, 1, 0, 0, 0, "mass, stiffness, damping, direction"},
    Row{"leg_load_sums", kPerLeg, sizeof(long long), 6, 1, 0, kScratch, 0, "the step's force and moment, fixed point"},
    Row{"leg_interval", kPerLegAndRig, sizeof(double), kLegIntervalDoubles, 1, 0, kSnapshot, 0,
        "the load interval so far: sums, maxima, minima"},
    Row{"leg_samples", kPerSampleSlot, sizeof(double), kLegSampleDoubles, 1, 0, kScratch, 0, "samples not yet taken"},
    Row{"members", kPerMember, sizeof(physics::Member), 1, 1, 0, 0, 0, "leg members"},
    Row{"bucket_start", kPerBucket, sizeof(int), 1, 1, 1, 0, 0, "member buckets"},
    Row{"bucket_members", kPerBucketEntry, sizeof(int), 1, 1, 0, 0, 0, "member of each bucket entry"},
    Row{"status", kOnce, 120, 1, 1, 0, kSnapshot, 0, "StepStatus"},
};

// The kick fused into the force pass (physics::SimParams::fused_kick, with recomputed shares):
// the buffers it writes the next step's kinematics into (current after the pass), and the
// reads and writes a step of the rows it changes. A step is then the force pass alone: x, v
// and w read once by it (and every 10th step by the check), not also read and written by the
// kick; the flags and the crushed depth read once; no crushing step; no force or torque
// stored (the plain pass that ends each `step` call writes them, a step in hundreds).
inline constexpr Row kFusedRows[] = {
    Row{"x_next", kPerParticle, sizeof(physics::Vec3), 1, 1, 0, kScratch, 1, "the next step's position, m",
        kRecomputed},
    Row{"v_next", kPerParticle, sizeof(physics::Vec3), 1, 1, 0, kScratch, 1, "the next step's half-step velocity",
        kRecomputed},
    Row{"w_next", kPerParticle, sizeof(physics::Vec3), 1, 1, 0, kScratch, 1, "the next step's angular velocity",
        kRecomputed},
    Row{"crush_next", kPerParticle, sizeof(float), 1, 1, 0, kScratch, 1, "the next step's crushed depth", kRecomputed},
};
struct RowTraffic {
  const char* name;
  double rw;
};
inline constexpr RowTraffic kFusedTraffic[] = {{"x", 1.1},        {"v", 1.1},   {"w", 1.1},   {"flags", 1},
                                               {"crush_step", 0}, {"force", 0}, {"torque", 0}};

}  // namespace icedem::fields
