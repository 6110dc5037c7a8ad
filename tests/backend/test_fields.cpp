// Claims about the one table of fields (sim/core/fields.h):
// - every buffer a stepper holds has a row: the table's estimate for the stepper's sizes is
//   its device_bytes() to the byte (less the backend's sort scratch), on a torn sheet with a
//   compliant leg, with either mode of the bonds' shares;
// - pack/unpack of whole particles: packing a snapshot's particles in two packets (odd and
//   even indices) and unpacking them gives every particle array, bond and contact of the
//   source under the new numbering (histories sign-flipped where a pair's order flips);
//   leaving particles out drops exactly the bonds and contacts that touch them.
#include <gtest/gtest.h>

#include "tests/support/fixtures.h"

#include <cstring>
#include <map>
#include <set>

#include "sim/backend/device_memory.h"
#include "sim/backend/migration.h"
#include "sim/backend/stepper.h"
#include "sim/core/bench_sheet.h"
#include "sim/core/material.h"

using namespace icedem;

namespace {
class FieldsTest : public test_support::BackendSuite {};

StepperOptions compliant_leg(const BenchSheet& b) {
  StepperOptions o;
  LegSpec leg;
  leg.cylinder = {1.0, -5.0, 5.0};
  leg.x = b.spec.length + 0.52;
  leg.y = 0.15 * b.spec.width;
  leg.compliant = {true, 1.0e4, 1.0e6, 0.05, {1, 0, 0}};
  add_leg(o.structure, leg);
  o.sample_every = 7;
  return o;
}

// A torn sheet run into the leg for a while, every fifth bond removed so that the list holds
// unbonded neighbours: broken bonds, contacts with histories.
BenchSheet loose_sheet() {
  BenchSheet b = make_bench_sheet(3000);
  HostState s = b.state;
  s.bonds.clear();
  s.bond_state.clear();
  for (std::size_t k = 0; k < b.state.bonds.size(); ++k)
    if (k % 5 != 0) {
      s.bonds.push_back(b.state.bonds[k]);
      s.bond_state.push_back(b.state.bond_state[k]);
    }
  b.state = s;
  return b;
}
struct Running {
  BenchSheet b = loose_sheet();
  StepperOptions o = compliant_leg(b);
  std::unique_ptr<Stepper> st;
  Running(Backend backend, int steps, physics::BondShares shares = physics::kSharesGathered, bool fused = false) {
    b.params.bond_shares = shares;
    b.params.fused_kick = fused;
    st = make_stepper(backend, b.state, b.params, o);
    st->step(steps);
    st->take_load_samples();
  }
};
}  // namespace

TEST_P(FieldsTest, EveryDeviceBufferHasARow) {
  for (const physics::BondShares shares : {physics::kSharesGathered, physics::kSharesRecomputed}) {
    Running r(backend_, 300, shares);
    const DeviceSizes z = r.st->device_sizes();
    EXPECT_EQ(z.particles, r.b.state.size());
    EXPECT_GT(z.slots, 0u);
    EXPECT_GT(z.members, 0u);
    EXPECT_EQ(z.bond_shares, shares);
    // Sort scratch is the backend's own (CUB temporary storage, the CPU's order array).
    EXPECT_EQ(r.st->device_bytes(), estimate_device_bytes(z) + z.scratch_bytes) << "shares mode " << shares;
    DeviceSizes other = z;
    other.bond_shares = shares == physics::kSharesGathered ? physics::kSharesRecomputed : physics::kSharesGathered;
    // Recomputed shares hold a second bond state (8 floats and a status) and no partner's
    // share (7 floats): 5 B a bond more for the same sizes.
    const double more = shares == physics::kSharesRecomputed ? 1.0 : -1.0;
    EXPECT_EQ(double(estimate_device_bytes(z)) - double(estimate_device_bytes(other)), more * 5.0 * double(z.bonds));
  }
  // The fused kick holds the next step's x, v, w (doubles) and crushed depth: 76 B a particle
  // more, with recomputed shares; with gathered ones it holds nothing (it does not act).
  for (const physics::BondShares shares : {physics::kSharesGathered, physics::kSharesRecomputed}) {
    Running r(backend_, 300, shares, true);
    const DeviceSizes z = r.st->device_sizes();
    EXPECT_TRUE(z.fused_kick);
    EXPECT_EQ(r.st->device_bytes(), estimate_device_bytes(z) + z.scratch_bytes) << "fused, shares mode " << shares;
    DeviceSizes unfused = z;
    unfused.fused_kick = false;
    const double more = shares == physics::kSharesRecomputed ? 76.0 : 0.0;
    EXPECT_EQ(double(estimate_device_bytes(z)) - double(estimate_device_bytes(unfused)), more * double(z.particles));
  }
}

TEST(FieldsTable, TrafficMatchesTheKernelsCount) {
  // The step's unique bytes as counted from the kernels (docs/performance.md "Roofline"): per
  // particle 257 (kick-drift) + 300 (force pass and gather) + 8.4 (check every 10 steps) + 12
  // (the crushed depth, read by the force pass, and its step, read by the gather and the
  // kick), less 96 since the kick takes the gather (force and torque written once by the
  // force pass and read once by the kick, not also read and written by a gather between),
  // less 64 since no orientation is kept (a quaternion of doubles read and written by the
  // drift), less 60 since the edge spring's anchor and normal (36) and the external force (24)
  // are read only where a flag says they act, plus 1 for that flag read by the force pass,
  // less 4 since the crushing step is written only where ice crushes: 354.4;
  // per bond 150 (the partner's share: 7 floats written and read; the strength share, read),
  // less 8 since the two modes' peak ratios are one (read and written): 142;
  // per list slot 36.
  const StepTraffic t = step_traffic(6.0, 2.0);
  EXPECT_NEAR(t.particles, 354.4, 1e-9);
  EXPECT_NEAR(t.bonds, 6.0 * 142, 1e-9);
  EXPECT_NEAR(t.slots, 2.0 * 36, 1e-9);
  // Recomputed shares: no partner's share (56 B a bond), but the higher particle reads the
  // bond's lower particle (4 B): 90 B a bond; the particles and slots as before.
  const StepTraffic r = step_traffic(6.0, 2.0, physics::kSharesRecomputed);
  EXPECT_NEAR(r.particles, 354.4, 1e-9);
  EXPECT_NEAR(r.bonds, 6.0 * 90, 1e-9);
  EXPECT_NEAR(r.slots, 2.0 * 36, 1e-9);
  // The kick fused into the force pass (recomputed shares): the kick's reads and writes of
  // x, v and w (144), of the flags (1) and of the crushing step (4) are gone, and so are the
  // force and torque (96); the next x, v, w (72) and crushed depth (4) are written once:
  // 354.4 - 245 + 76 = 185.4. The bonds and slots as before; with gathered shares, nothing
  // changes.
  const StepTraffic f = step_traffic(6.0, 2.0, physics::kSharesRecomputed, true);
  EXPECT_NEAR(f.particles, 185.4, 1e-9);
  EXPECT_NEAR(f.bonds, 6.0 * 90, 1e-9);
  EXPECT_NEAR(f.slots, 2.0 * 36, 1e-9);
  EXPECT_NEAR(step_traffic(6.0, 2.0, physics::kSharesGathered, true).total, t.total, 1e-9);
}

TEST_P(FieldsTest, PackUnpackCarriesWholeParticles) {
  Running r(backend_, 400);
  const StepperSnapshot s = r.st->snapshot();
  const std::size_t n = s.state.size();
  ASSERT_GT(s.l_p.size(), 0u) << "the test needs contacts";
  std::vector<int> even, odd;
  for (std::size_t i = 0; i < n; ++i) (i % 2 ? odd : even).push_back(static_cast<int>(i));
  const ParticlePacket packets[2] = {pack(s, r.b.state.bonds, odd), pack(s, r.b.state.bonds, even)};
  const Unpacked u = unpack(packets);
  ASSERT_EQ(u.state.size(), n);
  std::vector<int> old_of(n), new_of(n);
  for (std::size_t k = 0; k < n; ++k) old_of[k] = k < odd.size() ? odd[k] : even[k - odd.size()];
  for (std::size_t k = 0; k < n; ++k) new_of[old_of[k]] = static_cast<int>(k);
  for (std::size_t k = 0; k < n; ++k) {
    const int i = old_of[k];
#define ICEDEM_EXPECT_SAME(name, T, init, use, rw, doc) \
  EXPECT_EQ(0, std::memcmp(&u.state.name[k], &s.state.name[i], sizeof(T))) << #name " of particle " << i;
    ICEDEM_PARTICLE_FIELDS(ICEDEM_EXPECT_SAME)
#undef ICEDEM_EXPECT_SAME
    EXPECT_EQ(0, std::memcmp(&u.x_ref[k], &s.x_ref[i], sizeof(physics::Vec3f)));
  }
  // Bonds: the same set under the new numbering, states equal (shear and bend negated on a flip).
  ASSERT_EQ(u.state.bonds.size(), r.b.state.bonds.size());
  std::map<std::pair<int, int>, std::size_t> bond_at;
  for (std::size_t b = 0; b < u.state.bonds.size(); ++b) bond_at[{u.state.bonds[b].i, u.state.bonds[b].j}] = b;
  for (std::size_t b = 0; b < r.b.state.bonds.size(); ++b) {
    int i = new_of[r.b.state.bonds[b].i], j = new_of[r.b.state.bonds[b].j];
    const float sign = i < j ? 1.f : -1.f;
    if (i > j) std::swap(i, j);
    ASSERT_TRUE(bond_at.count({i, j}));
    const auto& a = u.state.bond_state[bond_at[{i, j}]];
    const auto& o = s.state.bond_state[b];
    EXPECT_EQ(a.shear.x, sign * o.shear.x);
    EXPECT_EQ(a.bend.y, sign * o.bend.y);
    EXPECT_EQ(a.twist, o.twist);
    EXPECT_EQ(a.r_max, o.r_max);
    EXPECT_EQ(a.status, o.status);
  }
  for (std::size_t b = 1; b < u.state.bonds.size(); ++b)
    EXPECT_TRUE(u.state.bonds[b - 1].i < u.state.bonds[b].i ||
                (u.state.bonds[b - 1].i == u.state.bonds[b].i && u.state.bonds[b - 1].j < u.state.bonds[b].j));
  // Contacts likewise.
  ASSERT_EQ(u.contacts.size(), s.l_p.size());
  std::map<std::pair<int, int>, physics::Vec3f> spring;
  for (std::size_t c = 0; c < u.contacts.size(); ++c) spring[u.contacts[c]] = u.springs[c];
  for (std::size_t c = 0; c < s.l_p.size(); ++c) {
    int i = new_of[s.l_p[c]], j = new_of[s.l_n[c]];
    const float sign = i < j ? 1.f : -1.f;
    if (i > j) std::swap(i, j);
    ASSERT_TRUE(spring.count({i, j}));
    EXPECT_EQ((spring[{i, j}].x), sign * s.spring[c].x);
  }

  // Compaction: every third particle dropped.
  std::vector<int> kept;
  std::set<int> dropped;
  for (std::size_t i = 0; i < n; ++i) (i % 3 == 0 ? (void)dropped.insert(int(i)) : kept.push_back(int(i)));
  const ParticlePacket one[1] = {pack(s, r.b.state.bonds, kept)};
  const Unpacked c = unpack(one);
  std::size_t bonds_left = 0, contacts_left = 0;
  for (const auto& b : r.b.state.bonds) bonds_left += !dropped.count(b.i) && !dropped.count(b.j);
  for (std::size_t k = 0; k < s.l_p.size(); ++k) contacts_left += !dropped.count(s.l_p[k]) && !dropped.count(s.l_n[k]);
  EXPECT_EQ(c.state.size(), kept.size());
  EXPECT_EQ(c.state.bonds.size(), bonds_left);
  EXPECT_EQ(c.contacts.size(), contacts_left);
  EXPECT_THROW(pack(s, r.b.state.bonds, std::vector<int>{0, 0}), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(Backends, FieldsTest, ::testing::Values("cpu", "cuda"),
                         [](const auto& info) { return info.param; });
