// Backend-parameterised claims: each test body runs on every backend; the cuda instance
// skips where no CUDA device is present (and says why).
#include <gtest/gtest.h>

#include "tests/support/fixtures.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "sim/backend/cpu/cpu_exec.h"
#include "sim/backend/stepper.h"
#include "sim/core/bench_sheet.h"
#include "sim/core/material.h"
#include "sim/core/sheet_builder.h"
#include "sim/io/vtk_writer.h"

#include <map>

using namespace icedem;
using physics::Vec3;

namespace {

class BackendTest : public test_support::BackendSuite {
 protected:
  std::unique_ptr<Stepper> make(const HostState& s, const physics::SimParams& p) {
    return make_stepper(backend_, s, p);
  }
};

IceMaterial test_ice() {
  IceMaterial m;
  m.density = 920;
  m.youngs_modulus = 1e9;
  m.poisson = 0.3;
  m.flexural_strength = 0.8e6;
  m.compressive_strength = 2.0e6;
  return m;
}

using test_support::no_gravity;

// Steps two steppers of the same particles and returns their states.
std::pair<HostState, HostState> step_both(Stepper& a, Stepper& b, const HostState& start, int steps) {
  a.step(steps);
  b.step(steps);
  std::pair<HostState, HostState> out{start, start};
  a.download(out.first);
  b.download(out.second);
  return out;
}

// Steps `first`, then returns a stepper resumed from its snapshot with the parameters `p`.
std::unique_ptr<Stepper> resumed_after(Stepper& first, int steps, Backend backend, const HostState& start,
                                       const physics::SimParams& p) {
  first.step(steps);
  const StepperSnapshot snap = first.snapshot();
  StepperOptions o;
  o.resume = &snap;  // read while the stepper is made
  return make_stepper(backend, start, p, o);
}

// Particles whose positions differ in any bit.
std::size_t positions_that_differ(const HostState& a, const HostState& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) n += std::memcmp(&a.x[i], &b.x[i], sizeof(Vec3)) != 0;
  return n;
}

HostState two_bonded(Vec3 a, Vec3 b) {
  HostState s;
  s.add_particle(a);
  s.add_particle(b);
  s.add_bond(0, 1, physics::norm(b - a));
  s.finalize_bonds();
  s.flags = {kParticleFixed, kParticleFixed};
  return s;
}

}  // namespace

// Eq. (1): pulled at constant rate, the normal force rises with K1 to F_max at delta_crit,
// softens linearly (K2) to zero at delta_f = 1.5 delta_crit and stays zero; within 1% of F_max.
TEST_P(BackendTest, BondPulledAtConstantRateFollowsEq1) {
  const double d = 0.25;
  HostState s = two_bonded({0, 0, 0}, {d, 0, 0});
  const auto p = make_params(test_ice(), d, no_gravity(), s);
  const double k1 = p.bond.kn * p.bond.area, fmax = p.bond.sigma_t * p.bond.area;
  const double dcrit = p.bond.sigma_t / p.bond.kn;
  s.v[1] = {dcrit / (400 * p.step.dt), 0, 0};
  auto st = make(s, p);
  double peak = 0, peak_at = 0;
  bool broken_seen = false;
  for (int k = 0; k < 700; ++k) {
    st->step(1);
    st->download(s);
    const double delta = s.x[1].x - s.x[0].x - d;
    const double f = s.force[0].x;
    const double r = delta / dcrit;
    const double expect = fmax * physics::softening_envelope(r, 1.5);
    ASSERT_NEAR(f, expect, 0.01 * fmax) << "delta/delta_crit = " << r;
    if (f > peak) peak = f, peak_at = delta;
    if (r >= 1.5) {
      EXPECT_EQ(s.bond_state[0].status, physics::kBondBroken);
      EXPECT_EQ(f, 0.0);
      broken_seen = true;
    }
  }
  EXPECT_TRUE(broken_seen);
  EXPECT_NEAR(peak, fmax, 0.01 * fmax);
  EXPECT_NEAR(peak_at, dcrit, 0.01 * dcrit);
  EXPECT_NEAR(k1 * dcrit, fmax, 1e-9 * fmax);
}

// Damage is irreversible: unloading from the softening branch and reloading follow the
// secant stiffness K1 * F_env(delta_max) / (F_max * r_max), then softening resumes.
TEST_P(BackendTest, BondUnloadsAlongReducedStiffness) {
  const double d = 0.25;
  HostState s = two_bonded({0, 0, 0}, {d, 0, 0});
  const auto p = make_params(test_ice(), d, no_gravity(), s);
  const double k1 = p.bond.kn * p.bond.area, fmax = p.bond.sigma_t * p.bond.area;
  const double dcrit = p.bond.sigma_t / p.bond.kn;
  const double rate = dcrit / (400 * p.step.dt);
  s.v[1] = {rate, 0, 0};
  auto st = make(s, p);
  st->step(500);  // r = 1.25
  st->download(s);
  const double rmax = (s.x[1].x - s.x[0].x - d) / dcrit;
  ASSERT_NEAR(rmax, 1.25, 0.01);
  const double secant = k1 * physics::softening_factor(rmax, 1.5);
  s.v[1] = {-rate, 0, 0};
  auto st2 = make(s, p);  // same state, reversed drive
  for (int k = 0; k < 300; ++k) {
    st2->step(1);
    st2->download(s);
    const double delta = s.x[1].x - s.x[0].x - d;
    ASSERT_NEAR(s.force[0].x, secant * delta, 0.01 * fmax) << "unloading, delta/dcrit " << delta / dcrit;
  }
  EXPECT_EQ(s.bond_state[0].status, physics::kBondSoftening);
  s.v[1] = {rate, 0, 0};
  auto st3 = make(s, p);
  for (int k = 0; k < 500; ++k) {
    st3->step(1);
    st3->download(s);
    const double delta = s.x[1].x - s.x[0].x - d;
    const double r = delta / dcrit;
    const double expect = r <= rmax ? secant * delta : fmax * physics::softening_envelope(r, 1.5);
    ASSERT_NEAR(s.force[0].x, expect, 0.01 * fmax) << "reloading, r " << r;
  }
}

// The same law in shear: tangential drive at constant rate, peak tau * A at tau / k_s.
TEST_P(BackendTest, BondShearedAtConstantRateFollowsEq1) {
  const double d = 0.25;
  HostState s = two_bonded({0, 0, 0}, {d, 0, 0});
  const auto p = make_params(test_ice(), d, no_gravity(), s);
  const double fmax = p.bond.tau * p.bond.area;
  const double dcrit = p.bond.tau / p.bond.ks;
  s.v[1] = {0, dcrit / (400 * p.step.dt), 0};
  auto st = make(s, p);
  double peak = 0;
  for (int k = 0; k < 700; ++k) {
    st->step(1);
    st->download(s);
    const double r = (s.x[1].y - s.x[0].y) / dcrit;
    const double expect = fmax * physics::softening_envelope(r, 1.5);
    ASSERT_NEAR(s.force[0].y, expect, 0.01 * fmax) << "shear r = " << r;
    peak = std::max(peak, s.force[0].y);
  }
  EXPECT_NEAR(peak, fmax, 0.01 * fmax);
  EXPECT_EQ(s.bond_state[0].status, physics::kBondBroken);
}

// Positions are held in double: a strain of 1e-5 on a bond 100 m from the origin still gives
// the bond force k_n A L0 1e-5 within 1% (float positions would resolve only ~8e-6 m there).
TEST_P(BackendTest, SmallStrainFarFromOriginResolved) {
  const double d = 0.25, strain = 1e-5;
  HostState s = two_bonded({100, 100, 0}, {100 + d * (1 + strain), 100, 0});
  s.bonds[0].rest = d;
  const auto p = make_params(test_ice(), d, no_gravity(), s);
  auto st = make(s, p);
  st->download(s);
  const double expect = p.bond.kn * p.bond.area * d * strain;
  EXPECT_NEAR(s.force[0].x, expect, 0.01 * expect);
  EXPECT_NEAR(s.force[1].x, -expect, 0.01 * expect);
}

namespace {
struct Totals {
  double energy;
  Vec3 momentum, angular;
  double scale_p, scale_l;
};

Totals totals(const HostState& s, const physics::SimParams& p) {
  Totals t{0, {0, 0, 0}, {0, 0, 0}, 0, 0};
  const double m = p.particle.mass, I = p.particle.inertia;
  for (std::size_t i = 0; i < s.size(); ++i) {
    t.energy += 0.5 * m * physics::norm2(s.v[i]) + 0.5 * I * physics::norm2(s.w[i]);
    t.momentum += m * s.v[i];
    t.angular += m * physics::cross(s.x[i], s.v[i]) + I * s.w[i];
    t.scale_p += m * physics::norm(s.v[i]);
    t.scale_l += m * physics::norm(physics::cross(s.x[i], s.v[i])) + I * physics::norm(s.w[i]);
  }
  for (std::size_t k = 0; k < s.bonds.size(); ++k)
    t.energy += physics::bond_energy(p.bond, s.bonds[k].rest, s.bond_state[k], s.x[s.bonds[k].i], s.x[s.bonds[k].j]);
  return t;
}
}  // namespace

// An undamped, unbroken bonded cluster: total energy (kinetic, rotational, bond springs)
// within 0.5% over 10,000 steps; linear and angular momentum to float round-off. Velocity
// Verlet's energy error is bounded and scales with dt^2: at dt = 0.05 sqrt(m/k) it stays
// near 0.15%; at the default 0.2 sqrt(m/k) it fluctuates by about 3% without drift.
TEST_P(BackendTest, BondedClusterConservesEnergyAndMomentum) {
  SheetSpec spec;
  HostState s = test_support::sheet(2.0, 1.5, 0.5, {0, 0, 0}, 0.25, &spec);
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.v[i] = {1e-3 * g(rng), 1e-3 * g(rng), 1e-3 * g(rng)};
    s.w[i] = {1e-2 * g(rng), 1e-2 * g(rng), 1e-2 * g(rng)};
  }
  IceMaterial ice = test_ice();
  ice.flexural_strength = ice.compressive_strength = 1e12;  // unbreakable
  ice.bond_damping_ratio = 0.0;                             // undamped
  NumericsSettings num = no_gravity();
  num.dt_safety = 0.05;
  const auto p = make_params(ice, spec.diameter, num, s);
  auto st = make(s, p);
  const Totals t0 = totals(s, p);
  double worst = 0;
  for (int k = 0; k < 100; ++k) {
    st->step(100);
    st->download(s);
    const Totals t = totals(s, p);
    worst = std::max(worst, std::abs(t.energy - t0.energy) / t0.energy);
    EXPECT_LT(physics::norm(t.momentum - t0.momentum), 1e-9 * t0.scale_p);
    EXPECT_LT(physics::norm(t.angular - t0.angular), 1e-5 * t0.scale_l);
  }
  EXPECT_LT(worst, 0.005) << "largest relative energy error over 10,000 steps";
  EXPECT_EQ(s.count_bonds(physics::kBondBroken), 0u);
}

// Two free spheres in a head-on collision: momentum conserved, restitution as set within 2%.
TEST_P(BackendTest, FreeSpheresCollideWithSetRestitution) {
  for (double e : {0.3, 0.5, 0.9}) {
    HostState s;
    s.add_particle({0, 0, 0});
    s.add_particle({0.2505, 0, 0});
    s.v[0] = {0.5, 0, 0};
    s.v[1] = {-0.5, 0, 0};
    IceMaterial ice = test_ice();
    ice.restitution = e;
    ice.friction = 0.0;
    NumericsSettings num = no_gravity();
    num.dt_safety = 0.01;  // the contact is resolved in ~220 steps (see docs/model.md)
    auto p = make_params(ice, 0.25, num, s);
    auto st = make(s, p);
    const double u = (s.v[1] - s.v[0]).x;
    const Vec3 p0 = p.particle.mass * (s.v[0] + s.v[1]);
    st->step(3000);
    st->download(s);
    ASSERT_GT(physics::norm(s.x[1] - s.x[0]), 0.25) << "spheres still in contact";
    const double un0 = u;
    const double un1 = (s.v[1] - s.v[0]).x;
    const Vec3 p1 = p.particle.mass * (s.v[0] + s.v[1]);
    EXPECT_LT(physics::norm(p1 - p0), 1e-9 * p.particle.mass);
    EXPECT_NEAR(-un1 / un0, e, 0.02 * e) << "restitution " << e;
  }
}

namespace {
// Every pair i < j sharing no bond whose surfaces, less their crushed depths, lie within
// the skin: |x_j - x_i| < 2R + skin - c_i - c_j, pulverised particles left out (the pairs
// that can touch before the next build, docs/model.md "Crushing").
std::set<std::pair<int, int>> brute_pairs(const HostState& s, const physics::SimParams& p) {
  std::set<std::pair<int, int>> out;
  const int n = static_cast<int>(s.size());
  const double reach = 2 * p.particle.radius + p.step.skin;
  auto crush = [&](int k) { return s.crush.empty() ? 0.0 : static_cast<double>(s.crush[k]); };
  auto dust = [&](int k) { return !s.crush.empty() && physics::pulverised(s.crush[k], p.particle.radius); };
  for (int i = 0; i < n; ++i) {
    if (dust(i)) continue;
    for (int j = i + 1; j < n; ++j) {
      const double cut = reach - crush(i) - crush(j);
      if (!dust(j) && physics::norm2(s.x[j] - s.x[i]) < cut * cut) out.emplace(i, j);
    }
  }
  return out;
}

void expect_list_matches(Stepper& st, const HostState& s) {
  // The current half list (L_p, L_n) of Table 1, as a snapshot holds it.
  const StepperSnapshot snap = st.snapshot();
  std::vector<std::pair<int, int>> list;
  for (std::size_t k = 0; k < snap.l_p.size(); ++k) list.emplace_back(snap.l_p[k], snap.l_n[k]);
  std::set<std::pair<int, int>> got(list.begin(), list.end());
  EXPECT_EQ(got.size(), list.size()) << "duplicate pairs in the list";
  for (const auto& [i, j] : list) EXPECT_LT(i, j);
  const auto want = brute_pairs(s, st.params());
  EXPECT_EQ(got.size(), want.size());
  EXPECT_TRUE(got == want) << "neighbour list differs from the O(N^2) search";
}
}  // namespace

// Paper's algorithm (cell sort, per-cell ranges, 27 cells, prefix sum, Table 1) against a
// brute-force search, pair for pair, on 20,000+ random particles.
TEST_P(BackendTest, NeighborListEqualsBruteForceRandom) {
  HostState s;
  std::mt19937 rng(3);
  const int n = 20000;
  const double d = 0.25, side = std::cbrt(n * 1.5) * d;
  std::uniform_real_distribution<double> u(0, side);
  for (int i = 0; i < n; ++i) s.add_particle({u(rng) - 7.0, u(rng) + 3.0, u(rng) - 1.0});
  NumericsSettings num = no_gravity();
  num.max_neighbors = 40;
  const auto p = make_params(test_ice(), d, num, s);
  auto st = make(s, p);
  expect_list_matches(*st, s);
}

// Crushed ice reaches less far and dust not at all (docs/model.md "Crushing"): on 20,000
// random particles with crushed depths from 0 to the whole radius, the list holds exactly
// the pairs within 2R + skin - c_i - c_j, none with a pulverised particle. Forty dust
// particles piled inside one particle's reach, as dust drifting through the ice gathers,
// leave that particle's row empty of them and the default max_neighbors (32) enough.
TEST_P(BackendTest, NeighborListReachesOverCrushedDepthsAndLeavesOutDust) {
  HostState s;
  std::mt19937 rng(11);
  const int n = 20000;
  const double d = 0.25, r = d / 2, side = std::cbrt(n * 1.5) * d;
  std::uniform_real_distribution<double> u(0, side), part(0.0, 1.0);
  for (int i = 0; i < n; ++i) s.add_particle({u(rng) - 7.0, u(rng) + 3.0, u(rng) - 1.0});
  for (int k = 0; k < 40; ++k) s.add_particle(s.x[0] + Vec3{0.02 * part(rng), 0.02 * part(rng), 0.02 * part(rng)});
  s.crush.assign(s.size(), 0.f);
  int dust = 0;
  for (int i = 1; i < n; ++i) {
    const double a = part(rng);
    if (a < 0.25) continue;
    s.crush[i] = a < 0.8 ? static_cast<float>(0.9 * r * part(rng)) : static_cast<float>(r);
    dust += a >= 0.8;
  }
  for (std::size_t k = n; k < s.size(); ++k) s.crush[k] = static_cast<float>(r);
  ASSERT_GT(dust, 1000);
  NumericsSettings num = no_gravity();
  num.max_neighbors = 40;  // the random placement's own rows (as NeighborListEqualsBruteForceRandom)
  const auto p = make_params(test_ice(), d, num, s);
  ASSERT_TRUE(physics::pulverised(s.crush[n], p.particle.radius));
  auto st = make(s, p);
  expect_list_matches(*st, s);
  const StepperSnapshot snap = st->snapshot();
  for (std::size_t k = 0; k < snap.l_p.size(); ++k) {
    ASSERT_LT(snap.l_n[k], n) << "pulverised particle " << snap.l_n[k] << " listed with " << snap.l_p[k];
    ASSERT_LT(snap.l_p[k], n) << "pulverised particle " << snap.l_p[k] << " listed";
  }

  // The pile alone at the default cap: particle 0 and 40 dust particles within 0.04 m.
  HostState pile;
  for (std::size_t k = 0; k < 41; ++k) pile.add_particle(s.x[k == 0 ? 0 : n - 1 + k]);
  pile.add_particle(s.x[0] + Vec3{0.9 * d, 0, 0});  // one intact neighbour within reach
  pile.crush.assign(pile.size(), static_cast<float>(r));
  pile.crush[0] = 0.f;
  pile.crush.back() = 0.f;
  const auto q = make_params(test_ice(), d, no_gravity(), pile);
  ASSERT_EQ(q.max_neighbors, NumericsSettings{}.max_neighbors);
  ASSERT_LT(q.max_neighbors, 40) << "the pile must overfill the default cap if dust were listed";
  auto ps = make(pile, q);
  ps->step(5);
  const StepperSnapshot ls = ps->snapshot();
  ASSERT_EQ(ls.l_p.size(), 1u) << "only the intact pair is listed";
  EXPECT_EQ(ls.l_p[0], 0);
  EXPECT_EQ(ls.l_n[0], 41);
}

// The same on a lattice sheet (22,000+ particles) jittered so pairs straddle the cut-off.
TEST_P(BackendTest, NeighborListEqualsBruteForceLattice) {
  SheetSpec spec;
  HostState s = test_support::sheet(25, 15, 0.7, {0, 0, 0}, 0.25, &spec);
  ASSERT_GE(s.size(), 20000u);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 0.01);
  for (auto& x : s.x) x = {x.x + g(rng), x.y + g(rng), x.z + g(rng)};
  // Unbonded: the list holds the pairs that share no bond (bonded pairs interact through
  // their bond, also once it has broken), so the lattice is searched without its bonds.
  s.bonds.clear();
  s.bond_state.clear();
  NumericsSettings num = no_gravity();
  const auto p = make_params(test_ice(), spec.diameter, num, s);
  auto st = make(s, p);
  expect_list_matches(*st, s);
}

// A list that must more than double between two builds: a lattice with no pair inside the
// cut-off is snapshotted, then resumed with its particles packed to 1.02 D (six neighbours
// each, about three slots a particle against the one held). The next build must size the
// list from its own count before filling it: the list equals the brute-force search and
// the run goes on.
TEST_P(BackendTest, NeighborListGrowsWhenTheIceCompactsBetweenBuilds) {
  const double d = 0.25;
  const int side = 16;
  auto lattice = [&](double a) {
    HostState s;
    for (int i = 0; i < side; ++i)
      for (int j = 0; j < side; ++j)
        for (int k = 0; k < side; ++k) s.add_particle({a * i, a * j, a * k});
    return s;
  };
  HostState sparse = lattice(2.0 * d);
  const auto p = make_params(test_ice(), d, no_gravity(), lattice(1.02 * d));
  ASSERT_LT(p.step.skin, d) << "the sparse lattice must hold no pair";
  auto st = make(sparse, p);
  st->step(1);
  StepperSnapshot snap = st->snapshot();
  ASSERT_TRUE(snap.l_p.empty()) << "the sparse lattice must hold no pair";
  const std::size_t held = st->list_stats().list_capacity;
  const HostState dense = lattice(1.02 * d);
  snap.state.x = dense.x;  // x_ref stays at the sparse lattice: the first check asks for a build
  StepperOptions o;
  o.resume = &snap;
  auto resumed = make_stepper(backend_, snap.state, p, o);
  resumed->step(30);
  const ListStats ls = resumed->list_stats();
  ASSERT_GE(ls.rebuilds, 1);
  EXPECT_GT(static_cast<std::size_t>(ls.list_slots), held) << "the list had to grow past what it held";
  EXPECT_GE(ls.list_capacity, static_cast<std::size_t>(ls.list_slots));
  HostState now = snap.state;
  resumed->download(now);
  expect_list_matches(*resumed, now);
}

// A NaN or blow-up stops the run with the step, the particle and a smaller time step.
TEST_P(BackendTest, BlowUpStopsWithMessage) {
  HostState s;
  s.add_particle({0, 0, 0});
  s.add_particle({0.2, 0, 0});  // deep overlap
  NumericsSettings num = no_gravity();
  IceMaterial ice = test_ice();
  ice.crushing_factor = 0;  // elastic contacts: the overlap's full force at a far too large step
  num.dt = 40 * make_params(ice, 0.25, num, s).step.dt;  // far above the stable step
  const auto p = make_params(ice, 0.25, num, s);
  auto st = make(s, p);
  try {
    st->step(2000);
    FAIL() << "expected the run to stop";
  } catch (const SimulationError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("step "), std::string::npos) << m;
    EXPECT_NE(m.find("particle "), std::string::npos) << m;
    EXPECT_NE(m.find("time step of"), std::string::npos) << m;
  }
}

// The run's extremes: a free particle thrown up at 3 m/s from 1 m above the waterline (no
// gravity) reports its speed and its height after the last status check within a check's
// travel (checks come every few steps); the extremes survive a checkpoint's snapshot.
TEST_P(BackendTest, ExtremesAreTheFastestAndHighestParticle) {
  // Particles 0 and 2 rise together at 3 m/s, bonded at their rest length (the bond holds);
  // particle 1 moves at 1 m/s. The fastest after the ramp is the higher index of the two
  // equal speeds, read where it is at the reading, with its one bond intact.
  HostState s;
  s.add_particle({0, 0, 1.0});
  s.add_particle({5, 0, 0});
  s.add_particle({0.25, 0, 1.0});
  s.add_bond(0, 2, 0.25);
  s.finalize_bonds();
  s.v[0] = {0, 0, 3.0};
  s.v[1] = {1.0, 0, 0};
  s.v[2] = {0, 0, 3.0};
  NumericsSettings num = no_gravity();
  num.drive_ramp = 0.0;
  const auto p = make_params(test_ice(), 0.25, num, s);
  auto st = make(s, p);
  st->step(1000);
  const Extremes e = st->extremes();
  const double t = st->time();
  EXPECT_NEAR(e.max_speed, 3.0, 1e-5);
  EXPECT_NEAR(e.max_speed_after_ramp, 3.0, 1e-5);
  EXPECT_LE(e.max_height, 1.0 + 3.0 * t + 1e-6);
  EXPECT_GE(e.max_height, 1.0 + 3.0 * (t - 20 * p.step.dt) - 1e-6);
  const FastestParticle& f = e.fastest;
  EXPECT_EQ(f.particle, 2);
  EXPECT_GT(f.time, 0.0);
  EXPECT_LE(f.time, t);
  EXPECT_NEAR(f.x.x, 0.25, 1e-9);
  EXPECT_NEAR(f.x.z, 1.0 + 3.0 * f.time, 1e-6);  // where it was at the reading
  EXPECT_NEAR(f.v.z, 3.0, 1e-5);
  EXPECT_EQ(f.bonds, 1);
  EXPECT_EQ(f.intact_bonds, 1);
  EXPECT_EQ(f.crushed_depth, 0.0);
  const StepperSnapshot snap = st->snapshot();
  StepperOptions o;
  o.resume = &snap;
  auto again = make_stepper(backend_, s, p, o);
  const Extremes r = again->extremes();
  EXPECT_NEAR(r.max_height, e.max_height, 1e-6);
  EXPECT_EQ(r.fastest.particle, f.particle);  // the reading travels with the checkpoint
  EXPECT_EQ(r.fastest.time, f.time);
  EXPECT_EQ(r.fastest.x.z, f.x.z);
}

// Recomputed bond shares (physics::kSharesRecomputed: the higher particle computes each of
// its bonds again instead of gathering the share its owner stored) compute the same bonds
// with the same arguments in the same order and add them at the same place in the sums. On a
// torn sheet (bonds softening, breaking and broken ones acting as contacts) the two modes
// give the same state after 1000 steps: on the CPU the same bits (positions, velocities,
// spins, every bond's history, the crushed depths), on the GPU, whose compiler may fuse the
// two computations' multiply-adds differently, positions within 1e-9 of the sheet's size and
// the same broken bonds. A resumed recomputing run goes on bit for bit.
TEST_P(BackendTest, RecomputedBondSharesGiveTheGatheredResult) {
  BenchSheet b = make_bench_sheet(10000);
  auto run = [&](physics::BondShares shares, HostState& out) {
    physics::SimParams p = b.params;
    p.bond_shares = shares;
    auto st = make(b.state, p);
    st->step(1000);
    st->download(out);
  };
  HostState gathered = b.state, recomputed = b.state;
  run(physics::kSharesGathered, gathered);
  run(physics::kSharesRecomputed, recomputed);
  double worst = 0;
  std::size_t differ = 0;
  for (std::size_t i = 0; i < gathered.size(); ++i) {
    worst = std::max(worst, physics::norm(gathered.x[i] - recomputed.x[i]));
    differ += std::memcmp(&gathered.x[i], &recomputed.x[i], sizeof(Vec3)) != 0 ||
              std::memcmp(&gathered.v[i], &recomputed.v[i], sizeof(Vec3)) != 0 ||
              std::memcmp(&gathered.w[i], &recomputed.w[i], sizeof(Vec3)) != 0 ||
              gathered.crush[i] != recomputed.crush[i];
  }
  std::size_t bonds_differ = 0, broken_differ = 0, broken = 0;
  for (std::size_t k = 0; k < gathered.bonds.size(); ++k) {
    const physics::BondState &p = gathered.bond_state[k], &q = recomputed.bond_state[k];
    bonds_differ += p.status != q.status || std::memcmp(&p.shear, &q.shear, sizeof(p.shear)) != 0 ||
                    std::memcmp(&p.bend, &q.bend, sizeof(p.bend)) != 0 || p.twist != q.twist || p.r_max != q.r_max;
    broken_differ += (p.status == physics::kBondBroken) != (q.status == physics::kBondBroken);
    broken += p.status == physics::kBondBroken;
  }
  EXPECT_GT(broken, 50u) << "the comparison should exercise fracture and broken-bond contacts";
  EXPECT_EQ(broken_differ, 0u) << "bonds broken in one mode only";
  if (backend_ == Backend::kCpu) {
    EXPECT_EQ(differ, 0u) << "particles whose state differs between the modes";
    EXPECT_EQ(bonds_differ, 0u) << "bonds whose history differs between the modes";
  } else {
    EXPECT_LT(worst, 1e-9 * b.spec.length) << "largest position difference " << worst << " m";
  }
  std::printf("gathered vs recomputed shares: %zu particles, %zu broken bonds, %zu particles differ, max |dx| %.3e m\n",
              gathered.size(), broken, differ, worst);

  // Resumed from a snapshot at step 500, a recomputing run ends where one that ran through does.
  physics::SimParams p = b.params;
  p.bond_shares = physics::kSharesRecomputed;
  auto first = make(b.state, p);
  auto resumed = resumed_after(*first, 500, backend_, b.state, p);
  const auto [through, again] = step_both(*first, *resumed, b.state, 500);
  std::size_t resume_differ = positions_that_differ(through, again);
  for (std::size_t k = 0; k < through.bonds.size(); ++k)
    resume_differ += std::memcmp(&through.bond_state[k].shear, &again.bond_state[k].shear, sizeof(physics::Vec3f)) != 0;
  EXPECT_EQ(resume_differ, 0u) << "positions and bond histories of the resumed run that differ";
}

// `numerics.bond_shares = "auto"` (the default) takes each backend's faster mode for the
// state's size: gathered shares on the CPU, where recomputing a bond costs 2.7 times; on CUDA
// gathered below kRecomputedSharesFromParticles (1.04-1.26 times faster up to 1e5 particles
// on the H100) and recomputed from it on (1.08 times on the truss scene's 331,585: each saves
// 56 B a bond; docs/performance.md). The stepper runs that mode, holds that mode's buffers,
// and gives the bits of the mode it takes.
TEST(BondSharesAuto, TakesTheModeMeasuredFasterForTheBackendAndSize) {
  const std::size_t from = kRecomputedSharesFromParticles;
  for (const std::size_t n : {std::size_t(3420), std::size_t(85056), from - 1, from, std::size_t(331585)}) {
    EXPECT_EQ(bond_shares_on(Backend::kCpu, physics::kSharesAuto, n), physics::kSharesGathered) << n;
    EXPECT_EQ(bond_shares_on(Backend::kCuda, physics::kSharesAuto, n),
              n >= from ? physics::kSharesRecomputed : physics::kSharesGathered)
        << n << " particles";
    for (const physics::BondShares set : {physics::kSharesGathered, physics::kSharesRecomputed})
      for (const Backend b : {Backend::kCpu, Backend::kCuda})
        EXPECT_EQ(bond_shares_on(b, set, n), set) << "a set mode stays";
  }
  EXPECT_GT(from, 99199u) << "the largest size measured faster with gathered shares";
  EXPECT_LT(from, 331585u) << "the smallest measured faster with recomputed shares";
}

TEST_P(BackendTest, AutoBondSharesTakeEachBackendsFasterMode) {
  BenchSheet b = make_bench_sheet(3000);
  ASSERT_EQ(b.params.bond_shares, physics::kSharesAuto) << "the default";
  const physics::BondShares want = bond_shares_on(backend_, physics::kSharesAuto, b.state.size());
  EXPECT_EQ(want, physics::kSharesGathered) << "a small sheet on either backend";
  auto st = make(b.state, b.params);
  EXPECT_EQ(st->params().bond_shares, want);
  if (backend_ == Backend::kCuda) {  // a sheet past the threshold takes recomputed shares
    BenchSheet big = make_bench_sheet(kRecomputedSharesFromParticles + 20000);
    ASSERT_GE(big.state.size(), kRecomputedSharesFromParticles);
    EXPECT_EQ(make(big.state, big.params)->params().bond_shares, physics::kSharesRecomputed);
  }
  physics::SimParams p = b.params;
  p.bond_shares = want;
  auto same = make(b.state, p);
  EXPECT_EQ(st->device_bytes(), same->device_bytes());
  const auto [a, c] = step_both(*st, *same, b.state, 300);
  EXPECT_EQ(positions_that_differ(a, c), 0u) << "particles where auto and the mode it takes differ";

  // A checkpoint resumes in the other mode (a run under "auto" moved between backends): a
  // recomputing run's snapshot at step 150, resumed with gathered shares, ends where a
  // gathered run that ran through does (on the CPU the same bits, the modes giving the same).
  physics::SimParams rec = b.params, gat = b.params;
  rec.bond_shares = physics::kSharesRecomputed;
  gat.bond_shares = physics::kSharesGathered;
  auto half = make(b.state, rec);
  auto resumed = resumed_after(*half, 150, backend_, b.state, gat);
  resumed->step(150);
  auto through = make(b.state, gat);
  through->step(300);
  HostState r = b.state, t = b.state;
  resumed->download(r);
  through->download(t);
  if (backend_ == Backend::kCpu) {
    EXPECT_EQ(positions_that_differ(r, t), 0u) << "particles where the resumed run differs";
  } else {
    double worst = 0;
    for (std::size_t i = 0; i < r.size(); ++i) worst = std::max(worst, physics::norm(r.x[i] - t.x[i]));
    EXPECT_LT(worst, 1e-9 * b.spec.length) << "largest position difference " << worst << " m";
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, BackendTest, ::testing::Values("cpu", "cuda"),
                         [](const auto& info) { return info.param; });

namespace {
// A beam of the HCP lattice: 40 D long (x), 3 rows wide, 4 layers high, clamped over its
// first three columns. Returns the static tip displacement under a total tip load `load`
// along `dir`; the caller relaxes it with mass-proportional damping near critical.
struct Beam {
  HostState s;
  physics::SimParams p;
  std::vector<int> tip;
  double x_clamp = 0, x_tip = 0, height = 0;
};

Beam make_beam(physics::Vec3 dir, double load) {
  Beam b;
  SheetSpec spec;
  spec.diameter = 0.25;
  spec.length = 40 * spec.diameter;
  spec.width = 3 * spec.diameter * std::sqrt(3.0) / 2.0 + 1e-9;
  const double layer = spec.diameter * std::sqrt(2.0 / 3.0);
  spec.thickness = spec.diameter + 3 * layer + 1e-9;
  build_sheet(spec, b.s);
  b.height = 4 * layer;
  double xmax = -1e9;
  for (const auto& x : b.s.x) xmax = std::max(xmax, x.x);
  for (std::size_t i = 0; i < b.s.size(); ++i) {
    if (b.s.x[i].x < 3 * spec.diameter) {
      b.s.flags[i] = kParticleFixed;
      b.x_clamp = std::max(b.x_clamp, b.s.x[i].x);
    }
    if (b.s.x[i].x > xmax - 0.6 * spec.diameter) b.tip.push_back(static_cast<int>(i));
  }
  double xt = 0;
  for (int i : b.tip) xt += b.s.x[i].x;
  b.x_tip = xt / b.tip.size();
  for (int i : b.tip) b.s.f_ext[i] = (load / b.tip.size()) * dir;
  IceMaterial ice = test_ice();
  ice.flexural_strength = ice.compressive_strength = 1e12;
  NumericsSettings num = no_gravity();
  num.dt_safety = 0.3;
  b.p = make_params(ice, spec.diameter, num, b.s);
  return b;
}

double relax_tip(Stepper& st, Beam& b, physics::Vec3 dir, int steps) {
  std::vector<physics::Vec3> x0 = b.s.x;
  st.step(steps);
  st.download(b.s);
  double u = 0;
  for (int i : b.tip) u += physics::dot(b.s.x[i] - x0[i], dir);
  return u / b.tip.size();
}
}  // namespace

// A bonded cantilever under a tip load deflects within 10% of Euler-Bernoulli,
// P L^3 / (3 E I), for the model's effective modulus: E A measured by pulling the same beam
// axially, and I = A h^2 / 12 with h = layers x layer spacing.
TEST_P(BackendTest, CantileverDeflectsAsEulerBernoulli) {
  const double load = 200.0;  // N, small strain, linear range
  // Axial stiffness from a tension test: E A = P L / u.
  Beam ax = make_beam({1, 0, 0}, load);
  const double L = ax.x_tip - ax.x_clamp;
  // First bending mode: omega ~ 3.52 sqrt(E I / (m' L^4)); critical mass-proportional damping.
  const double mline = ax.p.particle.mass * ax.s.size() / (ax.x_tip + 0.125);
  const double ea_guess = ax.p.bond.kn * ax.p.bond.area * 0.25 * 4.0;
  const double omega = 3.52 * std::sqrt(ea_guess * ax.height * ax.height / 12 / (mline * L * L * L * L));
  ax.p.step.damp_lin = ax.p.step.damp_rot = 2.0 * omega;
  auto st_ax = make(ax.s, ax.p);
  const int steps = static_cast<int>(8.0 / (omega * ax.p.step.dt));
  const double u_ax = relax_tip(*st_ax, ax, {1, 0, 0}, steps);
  const double ea = load * L / u_ax;

  Beam bd = make_beam({0, 0, -1}, load);
  bd.p.step.damp_lin = bd.p.step.damp_rot = 2.0 * omega;
  auto st_bd = make(bd.s, bd.p);
  const double u_bd = relax_tip(*st_bd, bd, {0, 0, -1}, steps);
  // The tip must be at rest: run longer and check that the deflection no longer changes.
  const double u_bd2 = u_bd + relax_tip(*st_bd, bd, {0, 0, -1}, steps / 4);
  EXPECT_NEAR(u_bd2, u_bd, 0.005 * u_bd) << "not yet static";
  const double ei = ea * bd.height * bd.height / 12.0;
  const double eb = load * L * L * L / (3.0 * ei);
  EXPECT_NEAR(u_bd2 / eb, 1.0, 0.10) << "tip deflection " << u_bd2 << " m, Euler-Bernoulli " << eb
                                     << " m, E_eff A = " << ea << " N, steps " << steps;
  std::printf("cantilever: deflection %.4e m, Euler-Bernoulli %.4e m (ratio %.3f), E_eff A %.4e N\n", u_bd2, eb,
              u_bd2 / eb, ea);
}

// CPU-vs-CUDA: the same 10,000-particle torn sheet stepped 1000 steps on both backends
// agrees (positions within 1e-5 of the sheet size, the same set of broken bonds), the GPU
// with each mode of the bond shares, one thread a particle and "auto"'s lanes (4 here).
TEST(CpuVsCuda, TornSheetAgreesAfter1000Steps) {
  if (!cuda_available()) GTEST_SKIP() << cuda_unavailable_reason();
  BenchSheet b = make_bench_sheet(10000);
  HostState a = b.state;
  auto cpu = make_stepper(Backend::kCpu, b.state, b.params);  // gathered shares (auto on the CPU)
  cpu->step(1000);
  cpu->download(a);
  // The GPU in both modes of the bond shares (for this size "auto" takes gathered ones).
  for (const int lanes : {1, 0})
    for (const physics::BondShares shares : {physics::kSharesRecomputed, physics::kSharesGathered}) {
      physics::SimParams p = b.params;
      p.bond_shares = shares;
      p.particle_lanes = lanes;
      HostState c = b.state;
      auto gpu = make_stepper(Backend::kCuda, b.state, p);
      gpu->step(1000);
      gpu->download(c);
      double worst = 0, moved = 0;
      for (std::size_t i = 0; i < a.size(); ++i) {
        worst = std::max(worst, physics::norm(a.x[i] - c.x[i]));
        moved = std::max(moved, physics::norm(a.x[i] - b.state.x[i]));
      }
      const double size = b.spec.length;
      EXPECT_LT(worst, 1e-5 * size) << "largest position difference " << worst << " m, GPU shares mode " << shares
                                    << ", lanes " << lanes;
      std::size_t broken = 0, differ = 0;
      for (std::size_t k = 0; k < a.bonds.size(); ++k) {
        broken += a.bond_state[k].status == physics::kBondBroken;
        differ += (a.bond_state[k].status == physics::kBondBroken) != (c.bond_state[k].status == physics::kBondBroken);
      }
      EXPECT_EQ(differ, 0u) << "bonds broken on one backend only, GPU shares mode " << shares << ", lanes " << lanes;
      EXPECT_GT(broken, 0u) << "the comparison should exercise fracture";
      std::printf(
          "cpu vs cuda (%s shares, %d lanes): %zu particles, max |dx| %.3e m (largest displacement %.3e m), %zu broken "
          "bonds\n",
          gpu->params().bond_shares == physics::kSharesRecomputed ? "recomputed" : "gathered",
          gpu->params().particle_lanes, a.size(), worst, moved, broken);
    }
}

// The CPU computes the force pass in blocks (the bond law vectorised across a block's bonds,
// then the breaking, broken and pulverised bonds in bond order); the GPU a particle at a
// time. On a torn sheet, with bonds softening and breaking and broken ones acting as
// contacts, the two forms give the same bits: positions, velocities, spins and every bond's
// history after 1000 steps. (With one OpenMP thread or two: neither form's sums depend on the
// schedule.)
TEST(CpuForcePass, BlocksGiveTheBitsOfTheParticleForm) {
  BenchSheet b = make_bench_sheet(10000);
  HostState blocks = b.state, particles = b.state;
  auto run = [&](bool in_blocks, HostState& out) {
    cpu::Exec::force_pass_in_blocks = in_blocks;
    auto st = make_stepper(Backend::kCpu, b.state, b.params);
    st->step(1000);
    st->download(out);
    cpu::Exec::force_pass_in_blocks = true;
  };
  run(true, blocks);
  run(false, particles);
  std::size_t differ = 0, broken = 0, softening = 0;
  for (std::size_t i = 0; i < blocks.size(); ++i)
    differ += std::memcmp(&blocks.x[i], &particles.x[i], sizeof(Vec3)) != 0 ||
              std::memcmp(&blocks.v[i], &particles.v[i], sizeof(Vec3)) != 0 ||
              std::memcmp(&blocks.w[i], &particles.w[i], sizeof(Vec3)) != 0;
  EXPECT_EQ(differ, 0u) << "particles whose state differs between the two forms";
  std::size_t bonds_differ = 0;
  for (std::size_t k = 0; k < blocks.bonds.size(); ++k) {
    const physics::BondState &p = blocks.bond_state[k], &q = particles.bond_state[k];
    bonds_differ += p.status != q.status || std::memcmp(&p.shear, &q.shear, sizeof(p.shear)) != 0 ||
                    std::memcmp(&p.bend, &q.bend, sizeof(p.bend)) != 0 || p.twist != q.twist || p.r_max != q.r_max;
    broken += p.status == physics::kBondBroken;
    softening += p.status == physics::kBondSoftening;
  }
  EXPECT_EQ(bonds_differ, 0u) << "bonds whose history differs between the two forms";
  EXPECT_GT(broken, 50u) << "the comparison should exercise fracture and broken-bond contacts";
  EXPECT_GT(softening, 0u) << "the comparison should exercise softening";
  std::printf("blocks vs particles: %zu particles, %zu bonds (%zu broken, %zu softening), identical\n", blocks.size(),
              blocks.bonds.size(), broken, softening);
}

// The tangential spring of a contact is carried across neighbour-list rebuilds: two pressed
// spheres sheared slowly keep F_t = k_t u_t (below the friction limit) while a fast third
// particle forces several rebuilds.
TEST_P(BackendTest, ContactHistorySurvivesRebuilds) {
  HostState s;
  s.add_particle({0, 0, 0});
  s.add_particle({0.249, 0, 0});  // 1 mm overlap
  s.add_particle({-3, 2, 0});     // runs through the grid, triggering rebuilds
  s.flags = {kParticleFixed, kParticleFixed, kParticleFree};
  IceMaterial ice = test_ice();
  ice.friction = 10.0;      // stay below the sliding limit
  ice.crushing_factor = 0;  // and elastic in the normal direction (1 mm is past the crushing force)
  NumericsSettings num = no_gravity();
  auto p = make_params(ice, 0.25, num, s);
  const double shear_rate = 1e-6 / p.step.dt;  // 1 um a step
  s.v[1] = {0, shear_rate, 0};
  s.v[2] = {0, 0.5 * p.step.skin / (10 * p.step.dt), 0};  // half a skin every 10 steps
  auto st = make(s, p);
  st->step(300);
  st->download(s);
  EXPECT_GE(st->list_stats().rebuilds, 5) << "the test needs rebuilds";
  const double ut = s.x[1].y - s.x[0].y;
  // Force on 0 along y: the tangential spring k_t u_t and dashpot c_t v_t, plus the normal
  // force's share -F_n n_y now that the line of centres has tilted by u_t / L.
  const Vec3 d = s.x[1] - s.x[0];
  const double L = physics::norm(d), ny = d.y / L;
  const double fn = p.contact.kn * (0.25 - L) - p.contact.damp_n * shear_rate * ny;
  const double expect = p.contact.kt * ut + p.contact.damp_t * shear_rate - fn * ny;
  EXPECT_NEAR(s.force[0].y, expect, 1e-3 * std::abs(expect));
}

// Floes computed on the device (label propagation) are the connected components of unbroken
// bonds: the same partition as a host union-find, each labelled by its smallest index.
TEST_P(BackendTest, FloeLabelsAreConnectedComponents) {
  BenchSheet b = make_bench_sheet(6000);
  // Break every bond that crosses x = L/2 or y = W/2: four floes.
  HostState& s = b.state;
  for (std::size_t k = 0; k < s.bonds.size(); ++k) {
    const auto& xi = s.x[s.bonds[k].i];
    const auto& xj = s.x[s.bonds[k].j];
    if ((xi.x - 0.5 * b.spec.length) * (xj.x - 0.5 * b.spec.length) < 0 ||
        (xi.y - 0.5 * b.spec.width) * (xj.y - 0.5 * b.spec.width) < 0)
      s.bond_state[k].status = physics::kBondBroken;
  }
  auto st = make(s, b.params);
  const std::vector<int> dev = st->floe_labels();
  const std::vector<int> host = io::floe_ids(s);
  ASSERT_EQ(dev.size(), host.size());
  std::map<int, int> dev_of_host, host_of_dev;
  for (std::size_t i = 0; i < dev.size(); ++i) {
    EXPECT_LE(dev[i], static_cast<int>(i));
    EXPECT_EQ(dev[dev[i]], dev[i]) << "a label is its component's smallest index";
    EXPECT_EQ(dev[i], host[i]) << "the host's labels (VTK) are the device's (the film)";
    dev_of_host.emplace(host[i], dev[i]);
    host_of_dev.emplace(dev[i], host[i]);
  }
  EXPECT_EQ(dev_of_host.size(), 4u) << "four floes";
}
