#include "sim/backend/device_memory.h"

#include <cstring>
#include <iterator>
#include <stdexcept>
#include <vector>

#include "sim/backend/kernels/views.h"
#include "sim/core/fields.h"

namespace icedem {
namespace {

double count_of(fields::Per per, const DeviceSizes& z) {
  switch (per) {
    case fields::kPerParticle:
      return double(z.particles);
    case fields::kPerBond:
      return double(z.bonds);
    case fields::kPerSlot:
      return double(z.slots);
    case fields::kPerCell:
      return double(z.cells);
    case fields::kPerLeg:
      return double(z.legs);
    case fields::kPerLegAndRig:
      return z.legs ? double(z.legs) + 1 : 0;
    case fields::kPerMember:
      return double(z.members);
    case fields::kPerBucket:
      return double(z.buckets);
    case fields::kPerBucketEntry:
      return double(z.bucket_entries);
    case fields::kPerSampleSlot:
      return z.legs ? double(fields::kSampleSlots) * (double(z.legs) + 1) : 0;
    case fields::kOnce:
      return 1;
  }
  return 0;
}

}  // namespace

// The table's rows, with the fused kick's after them.
static std::vector<fields::Row> fused_rows(bool fused) {
  std::vector<fields::Row> rows(std::begin(fields::kRows), std::end(fields::kRows));
  if (fused) rows.insert(rows.end(), std::begin(fields::kFusedRows), std::end(fields::kFusedRows));
  return rows;
}

// Whether a run of `particles` particles with these shares holds the row.
bool held(const fields::Row& r, physics::BondShares s, std::size_t particles) {
  s = bond_shares_on(Backend::kCuda, s, particles);  // the estimates are of the device
  return (r.shares & (s == physics::kSharesRecomputed ? fields::kRecomputed : fields::kGathered)) != 0;
}

std::size_t estimate_device_bytes(const DeviceSizes& z) {
  double b = 0;
  const bool fused =
      z.fused_kick && bond_shares_on(Backend::kCuda, z.bond_shares, z.particles) == physics::kSharesRecomputed;
  for (const fields::Row& r : fused_rows(fused)) {
    if (!held(r, z.bond_shares, z.particles)) continue;
    const double n = count_of(r.per, z);
    // A per-item array of no items is not allocated, but CSR row starts hold their closing
    // entry and the member buckets their one start even then.
    const double elements = n * r.width + ((n > 0 || r.per == fields::kPerBucket) ? r.extra : 0);
    b += double(r.bytes) * r.copies * elements;
  }
  return static_cast<std::size_t>(b);
}

DeviceSizes expected_sizes(std::size_t particles, std::size_t bonds, const physics::SimParams& p, const Structure& st) {
  DeviceSizes z;
  z.particles = particles;
  z.bonds = bonds;
  z.slots = 2 * particles;
  z.cells = static_cast<std::size_t>(p.grid.nx) * p.grid.ny * p.grid.nz;
  z.legs = st.legs.size();
  z.members = st.members.size();
  z.bond_shares = p.bond_shares;
  z.fused_kick = p.fused_kick;
  return z;
}

StepTraffic step_traffic(double bonds_per_particle, double slots_per_particle, physics::BondShares shares,
                         bool fused_kick) {
  if (shares == physics::kSharesAuto)
    throw std::invalid_argument("step_traffic: the mode that ran, not \"auto\" (which depends on the size)");
  const bool fused = fused_kick && shares == physics::kSharesRecomputed;
  StepTraffic t;
  for (const fields::Row& r : fused_rows(fused)) {
    if (!held(r, shares, 0)) continue;
    double rw = r.rw;
    if (fused)
      for (const fields::RowTraffic& o : fields::kFusedTraffic)
        if (std::strcmp(o.name, r.name) == 0) rw = o.rw;
    const double per_item = double(r.bytes) * r.width * rw;
    if (r.per == fields::kPerParticle) t.particles += per_item;
    if (r.per == fields::kPerBond) t.bonds += bonds_per_particle * per_item;
    if (r.per == fields::kPerSlot) t.slots += slots_per_particle * per_item;
  }
  t.total = t.particles + t.bonds + t.slots;
  return t;
}

}  // namespace icedem
