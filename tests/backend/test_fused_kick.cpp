// Claims about `numerics.fused_kick` (physics::SimParams::fused_kick: with recomputed shares
// the force pass takes the next step's kick and drift, so that a step is one pass):
// - on a torn sheet (bonds softening and breaking, broken ones acting as contacts) the fused
//   run gives the bits of the unfused one, x, v, w, the crushed depth and every bond's
//   history, whether it is stepped in one call or in calls of a few steps (the last pass of
//   each call is a plain one);
// - on the quickstart's first second (the cylinder, water, the drive's ramp, the edge springs) every load
//   sample of the leg and the state after it are the unfused run's bit for bit;
//   so does the cylinder on a spring (compliant: the leg's motion, advanced after each pass);
// - so do three legs loaded at once, one of them compliant, and the rig's base shear and
//   overturning moment;
// - with gathered shares the key changes nothing (no fused pass: its force is not whole).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/core/bench_sheet.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"
#include "tests/support/fixtures.h"

using namespace icedem;

namespace {

class FusedKickTest : public test_support::BackendSuite {};

// Particles and bonds whose state differs between two downloads, bit for bit.
std::size_t states_that_differ(const HostState& a, const HostState& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    n += std::memcmp(&a.x[i], &b.x[i], sizeof(physics::Vec3)) != 0 ||
         std::memcmp(&a.v[i], &b.v[i], sizeof(physics::Vec3)) != 0 ||
         std::memcmp(&a.w[i], &b.w[i], sizeof(physics::Vec3)) != 0 || a.crush[i] != b.crush[i] ||
         a.crush_step[i] != b.crush_step[i] || std::memcmp(&a.force[i], &b.force[i], sizeof(physics::Vec3)) != 0;
  for (std::size_t k = 0; k < a.bond_state.size(); ++k) {
    const physics::BondState &p = a.bond_state[k], &q = b.bond_state[k];
    n += p.status != q.status || std::memcmp(&p.shear, &q.shear, sizeof(p.shear)) != 0 ||
         std::memcmp(&p.bend, &q.bend, sizeof(p.bend)) != 0 || p.twist != q.twist || p.r_max != q.r_max;
  }
  return n;
}

TEST_P(FusedKickTest, TornSheetGivesTheUnfusedBits) {
  BenchSheet b = make_bench_sheet(10000);
  auto run = [&](physics::BondShares shares, bool fused, int chunk) {
    physics::SimParams p = b.params;
    p.bond_shares = shares;
    p.fused_kick = fused;
    auto st = make_stepper(backend_, b.state, p);
    for (int done = 0; done < 1000; done += chunk) st->step(std::min(chunk, 1000 - done));
    HostState out = b.state;
    st->download(out);
    return out;
  };
  const HostState plain = run(physics::kSharesRecomputed, false, 1000);
  std::size_t broken = 0;
  for (const auto& s : plain.bond_state) broken += s.status == physics::kBondBroken;
  EXPECT_GT(broken, 50u) << "the comparison should exercise fracture and broken-bond contacts";
  for (const int chunk : {1000, 7, 1}) {
    SCOPED_TRACE(chunk);
    EXPECT_EQ(states_that_differ(plain, run(physics::kSharesRecomputed, true, chunk)), 0u)
        << "particles and bonds whose state differs with the kick fused, in calls of " << chunk << " steps";
  }
  EXPECT_EQ(states_that_differ(run(physics::kSharesGathered, false, 1000), run(physics::kSharesGathered, true, 1000)),
            0u)
      << "gathered shares: the key changed the run";
  std::printf("fused kick: %zu particles, %zu broken bonds, the same bits in calls of 1000, 7 and 1 steps\n",
              plain.size(), broken);
}

// A scene's first second with the kick fused and without, compared sample by sample (every
// leg's loads, interval means and maxima and offset, and the rig's base shear and overturning
// moment): the fused pass takes its own LegStep, run after every particle's loads are in
// (on the GPU by the pass's last block), where the unfused pass leaves it to the next kick.
// `compliant`: which legs stand on a soft spring, so that they move under the loads.
void expect_loads_unfused(Backend backend, const char* scene_file, std::vector<std::string> sets,
                          const std::vector<int>& compliant) {
  sets.emplace_back("render.enabled=false");
  for (int l : compliant)
    for (const char* kv : {"compliant.mass=2.0e4", "compliant.stiffness=2.0e6", "compliant.damping_ratio=0.02",
                           "compliant.direction=[1.0, 0.0, 0.0]"})
      sets.push_back("legs." + std::to_string(l) + "." + kv);
  const scene::SceneDesc d = scene::load_scene(std::string(ICEDEM_SOURCE_DIR "/scenes/") + scene_file, sets);
  auto run = [&](bool fused, std::vector<LoadSample>& loads) {
    scene::Simulation sim = scene::build_simulation(d);
    sim.params.bond_shares = physics::kSharesRecomputed;
    sim.params.fused_kick = fused;
    auto st = make_stepper(backend, sim.state, sim.params, sim.options);
    const int chunk = static_cast<int>(0.05 / sim.params.step.dt);
    for (int c = 0; c < 20; ++c) {
      st->step(chunk);
      for (const LoadSample& s : st->take_load_samples()) loads.push_back(s);
    }
    HostState out = sim.state;
    st->download(out);
    return out;
  };
  std::vector<LoadSample> plain_loads, fused_loads;
  const HostState plain = run(false, plain_loads), fused = run(true, fused_loads);
  ASSERT_EQ(plain_loads.size(), fused_loads.size());
  ASSERT_FALSE(plain_loads.empty());
  const std::size_t legs = plain_loads[0].legs.size();
  std::vector<std::size_t> loaded(legs, 0);
  std::size_t differ = 0;
  std::vector<double> moved(legs, 0.0);
  // Where samples differ: in which quantities, and by how much at most (relative), to tell a
  // rounding apart from a load that went missing.
  std::size_t differ_legs = 0, differ_rig = 0;
  double largest = 0.0;
  auto rel = [&largest](double a, double b) {
    if (a != b) largest = std::max(largest, std::abs(a - b) / std::max(std::abs(a), std::abs(b)));
  };
  for (std::size_t k = 0; k < plain_loads.size(); ++k) {
    for (std::size_t l = 0; l < legs; ++l) {
      const LegLoad &a = plain_loads[k].legs[l], &b = fused_loads[k].legs[l];
      loaded[l] += a.force.x != 0.0;
      moved[l] = std::max(moved[l], std::abs(a.offset.x));
      const bool d = std::memcmp(&a.force, &b.force, sizeof(a.force)) != 0 ||
                     std::memcmp(&a.moment, &b.moment, sizeof(a.moment)) != 0 ||
                     std::memcmp(&a.max_force, &b.max_force, sizeof(a.max_force)) != 0 ||
                     std::memcmp(&a.mean_force, &b.mean_force, sizeof(a.mean_force)) != 0 ||
                     std::memcmp(&a.offset, &b.offset, sizeof(a.offset)) != 0;
      differ += d;
      differ_legs += d;
      for (const auto& [p, q] : {std::pair{a.force, b.force}, std::pair{a.moment, b.moment},
                                 std::pair{a.max_force, b.max_force}, std::pair{a.mean_force, b.mean_force}})
        rel(p.x, q.x), rel(p.y, q.y), rel(p.z, q.z);
    }
    const RigLoad &a = plain_loads[k].rig, &b = fused_loads[k].rig;
    const bool d = std::memcmp(&a, &b, sizeof(RigLoad)) != 0;
    differ += d;
    differ_rig += d;
    rel(a.mean_shear, b.mean_shear), rel(a.max_shear, b.max_shear);
    rel(a.mean_overturning, b.mean_overturning), rel(a.max_overturning, b.max_overturning);
  }
  if (differ)
    std::printf("%s: %zu leg and %zu rig samples differ, by %.3g at most (relative)\n", scene_file, differ_legs,
                differ_rig, largest);
  for (std::size_t l = 0; l < legs; ++l) {
    EXPECT_GT(loaded[l], 5u) << "the ice never reached leg " << l;
    const bool springs = std::find(compliant.begin(), compliant.end(), static_cast<int>(l)) != compliant.end();
    if (springs)
      EXPECT_GT(moved[l], 1e-6) << "compliant leg " << l << " never moved (m)";
    else
      EXPECT_EQ(moved[l], 0.0) << "rigid leg " << l << " moved (m)";
    std::printf("%s, 1 s: leg %zu%s: %zu load samples (%zu loaded), largest offset %.3g m\n", scene_file, l,
                springs ? " (compliant)" : "", plain_loads.size(), loaded[l], moved[l]);
  }
  EXPECT_EQ(differ, 0u) << "load samples (legs and rig) that differ with the kick fused";
  EXPECT_EQ(states_that_differ(plain, fused), 0u) << "particles and bonds whose state differs with the kick fused";
}

TEST_P(FusedKickTest, LegLoadsOfTheQuickstartAreTheUnfusedOnes) {
  expect_loads_unfused(backend_, "quickstart.toml", {}, {});
}

TEST_P(FusedKickTest, CompliantLegMovesAsWithoutTheFusedKick) {
  expect_loads_unfused(backend_, "quickstart.toml", {}, {0});
}

// Three cylinders abreast at the edge of a short sheet, the middle one compliant: every leg
// loaded from the start, and the rig's sums over them.
TEST_P(FusedKickTest, ThreeLegsAndTheRigAsWithoutTheFusedKick) {
  expect_loads_unfused(
      backend_, "triangle-small.toml",
      {"sheet.length=8.0", "legs.0.x=8.55", "legs.1.x=8.55", "legs.2.x=8.55", "legs.1.y=2.5", "legs.2.y=-2.5"}, {1});
}

INSTANTIATE_TEST_SUITE_P(Backends, FusedKickTest, ::testing::Values("cpu", "cuda"),
                         [](const auto& info) { return info.param; });

}  // namespace
