// Claims about `numerics.particle_lanes`, the CUDA threads that compute one particle's force
// pass together (sim/backend/cuda/particle_lanes.cuh):
// - "auto" takes the widest power of two up to kAutoParticleLanesMax whose threads fit
//   kAutoParticleLaneThreads, one lane for a large state, and one lane on the CPU;
// - on CUDA every width gives the one-thread result: on a torn sheet (bonds softening and
//   breaking, broken ones acting as contacts), in both modes of the bond shares, the state
//   after 1000 steps lies within 1e-9 of the sheet's size of the one-lane run with the same
//   broken bonds (the compiler may fuse the multiply-adds of the two kernels differently), and
//   a width run twice gives the same bits (its sums do not depend on the schedule);
// - the legs' loads are recorded once a particle, not once a lane: the quickstart's first
//   loaded samples at 16 lanes are those of one lane.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/core/bench_sheet.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

using namespace icedem;

TEST(ParticleLanesAuto, FillsTheCardsThreadsForASmallStateAndOneLaneOnTheCpu) {
  for (const std::size_t n :
       {std::size_t(1), std::size_t(3420), std::size_t(10000), std::size_t(85056), std::size_t(331585)}) {
    const int w = particle_lanes_on(Backend::kCuda, 0, n);
    EXPECT_GE(w, 1);
    EXPECT_LE(w, kAutoParticleLanesMax);
    EXPECT_TRUE(physics::particle_lanes_valid(w)) << w;
    if (w > 1) {
      EXPECT_LE(n * static_cast<std::size_t>(w), kAutoParticleLaneThreads) << n << " particles";
    }
    if (w < kAutoParticleLanesMax) {
      EXPECT_GT(n * static_cast<std::size_t>(2 * w), kAutoParticleLaneThreads) << n << " particles: twice would fit";
    }
    EXPECT_EQ(particle_lanes_on(Backend::kCpu, 0, n), 1) << n;
    EXPECT_EQ(particle_lanes_on(Backend::kCuda, 8, n), 8) << "a set width stays";
  }
  // The widths that ran fastest side by side (H200, docs/performance.md).
  EXPECT_EQ(particle_lanes_on(Backend::kCuda, 0, 3420), 8);    // the quickstart
  EXPECT_EQ(particle_lanes_on(Backend::kCuda, 0, 85056), 2);   // JZ20-2
  EXPECT_EQ(particle_lanes_on(Backend::kCuda, 0, 99199), 2);   // the truss bench's sheet
  EXPECT_EQ(particle_lanes_on(Backend::kCuda, 0, 331585), 1);  // the rigs
  EXPECT_THROW(particle_lanes_on(Backend::kCuda, 3, 100), std::invalid_argument);
  EXPECT_THROW(particle_lanes_on(Backend::kCuda, 64, 100), std::invalid_argument);
}

TEST(CudaParticleLanes, EveryWidthGivesTheOneThreadResult) {
  if (!cuda_available()) GTEST_SKIP() << cuda_unavailable_reason();
  BenchSheet b = make_bench_sheet(10000);
  auto run = [&](physics::BondShares shares, int lanes) {
    physics::SimParams p = b.params;
    p.bond_shares = shares;
    p.particle_lanes = lanes;
    auto st = make_stepper(Backend::kCuda, b.state, p);
    EXPECT_EQ(st->params().particle_lanes, lanes);
    st->step(1000);
    HostState out = b.state;
    st->download(out);
    return out;
  };
  for (const physics::BondShares shares : {physics::kSharesGathered, physics::kSharesRecomputed}) {
    const HostState one = run(shares, 1);
    std::size_t broken = 0;
    for (const auto& s : one.bond_state) broken += s.status == physics::kBondBroken;
    EXPECT_GT(broken, 50u) << "the comparison should exercise fracture and broken-bond contacts";
    for (const int lanes : {2, 8, 32}) {
      const HostState w = run(shares, lanes);
      double worst = 0;
      for (std::size_t i = 0; i < one.size(); ++i) worst = std::max(worst, physics::norm(one.x[i] - w.x[i]));
      std::size_t broken_differ = 0;
      for (std::size_t k = 0; k < one.bonds.size(); ++k)
        broken_differ +=
            (one.bond_state[k].status == physics::kBondBroken) != (w.bond_state[k].status == physics::kBondBroken);
      EXPECT_LT(worst, 1e-9 * b.spec.length) << lanes << " lanes, shares " << physics::bond_shares_name(shares);
      EXPECT_EQ(broken_differ, 0u) << lanes << " lanes: bonds broken in one run only";
      std::printf("%s shares, %d lanes against 1: max |dx| %.3e m, %zu broken bonds\n",
                  physics::bond_shares_name(shares), lanes, worst, broken);
    }
    const HostState a = run(shares, 8), c = run(shares, 8);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      differ += std::memcmp(&a.x[i], &c.x[i], sizeof(physics::Vec3)) != 0 ||
                std::memcmp(&a.v[i], &c.v[i], sizeof(physics::Vec3)) != 0 ||
                std::memcmp(&a.w[i], &c.w[i], sizeof(physics::Vec3)) != 0;
    EXPECT_EQ(differ, 0u) << "particles whose state differs between two runs at 8 lanes";
  }
}

TEST(CudaParticleLanes, LegLoadsAreRecordedOncePerParticle) {
  if (!cuda_available()) GTEST_SKIP() << cuda_unavailable_reason();
  const scene::SceneDesc d = scene::load_scene(ICEDEM_SOURCE_DIR "/scenes/quickstart.toml", {"render.enabled=false"});
  auto first_loads = [&](int lanes) {
    scene::Simulation sim = scene::build_simulation(d);
    sim.params.particle_lanes = lanes;
    auto st = make_stepper(Backend::kCuda, sim.state, sim.params, sim.options);
    EXPECT_EQ(st->params().particle_lanes, lanes);
    std::vector<double> fx;
    const int chunk = static_cast<int>(0.1 / sim.params.step.dt);
    for (int c = 0; c < 40 && fx.size() < 5; ++c) {
      st->step(chunk);
      for (const LoadSample& s : st->take_load_samples())
        if (fx.size() < 5 && (!fx.empty() || s.legs[0].force.x != 0.0)) fx.push_back(s.legs[0].force.x);
    }
    return fx;
  };
  const std::vector<double> one = first_loads(1), sixteen = first_loads(16);
  ASSERT_EQ(one.size(), 5u) << "the ice never reached the cylinder";
  ASSERT_EQ(sixteen.size(), 5u);
  double largest = 0;
  for (double f : one) largest = std::max(largest, std::abs(f));
  for (std::size_t k = 0; k < one.size(); ++k) {
    std::printf("sample %zu after the first contact: Fx %.6e N (1 lane), %.6e N (16 lanes)\n", k, one[k], sixteen[k]);
    EXPECT_NEAR(sixteen[k], one[k], 1e-3 * largest) << "sample " << k;
  }
}
