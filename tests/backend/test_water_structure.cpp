// Backend-parameterised claims about water, drive and legs.
#include <gtest/gtest.h>

#include "tests/support/fixtures.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/core/material.h"
#include "sim/core/sheet_builder.h"
#include "sim/core/structure.h"
#include "sim/io/jam_output.h"

using namespace icedem;
using physics::Vec3;

namespace {

class WaterTest : public test_support::BackendSuite {};

struct Floe {
  SheetSpec spec;
  HostState s;
  physics::SimParams p;
  SheetLayout layout;
};

Floe make_floe(double length, double width, double thickness, const WaterSettings& w, double z_bottom) {
  Floe f;
  f.s = test_support::sheet(length, width, thickness, {0, 0, z_bottom}, 0.25, &f.spec);
  f.layout = sheet_layout(f.spec);
  IceMaterial ice;
  ice.density = 930;
  NumericsSettings num;
  const PlateInfo plate{thickness, f.layout.layers};
  f.p = make_params(ice, f.spec.diameter, num, f.s, w, &plate);
  return f;
}

double mean_bottom(const Floe& f, const HostState& s) {
  // The plate's bottom face: lowest layer centres minus their slab below.
  double z = 0;
  int n = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (f.s.x[i].z - f.s.slab_lo[i] < f.spec.origin.z + 1e-6) {
      z += s.x[i].z - s.slab_lo[i];
      ++n;
    }
  return z / n;
}

}  // namespace

// A free sheet released above its equilibrium settles to the draft rho_i / rho_w h within 2%
// and stops oscillating.
TEST_P(WaterTest, FreeSheetSettlesToDraft) {
  WaterSettings w;
  w.enabled = true;
  w.density = 1035;
  const double h = 0.5;
  Floe f = make_floe(2.0, 2.0, h, w, -0.2);  // released with a 0.2 m draft, well above rest
  auto st = make_stepper(backend_, f.s, f.p);
  HostState s = f.s;
  st->step(static_cast<int>(6.0 / f.p.step.dt));  // 6 s (about 4 heave periods), then 0.5 s more
  st->download(s);
  const double draft0 = -mean_bottom(f, s);
  double heave = 0;
  for (int k = 0; k < 10; ++k) {
    st->step(static_cast<int>(0.05 / f.p.step.dt));
    st->download(s);
    double vz = 0;
    for (const auto& v : s.v) vz += v.z;
    heave = std::max(heave, std::abs(vz / s.size()));
  }
  const double draft = -mean_bottom(f, s);
  const double expect = 930.0 / 1035.0 * h;
  EXPECT_NEAR(draft / expect, 1.0, 0.02) << "draft " << draft << " m, expected " << expect << " m";
  EXPECT_LT(std::abs(draft - draft0), 0.002 * expect) << "the draft still changes";
  EXPECT_LT(heave, 1e-3) << "the sheet still heaves (largest mean vertical speed, m/s)";
  EXPECT_EQ(s.count_bonds(physics::kBondBroken), 0u);
}

// With the sphere-cap buoyancy model the sheet floats where the submerged cap volumes carry
// its weight: sum pi z^2 (3R - z)/3 = (rho_i / rho_w) N V.
TEST_P(WaterTest, SphereBuoyancyCarriesWeight) {
  WaterSettings w;
  w.enabled = true;
  w.density = 1035;
  w.model = physics::kBuoyancySphere;
  SheetSpec spec;
  spec.length = spec.width = 2.0;
  spec.thickness = 0.5;
  spec.diameter = 0.25;
  spec.origin = {0, 0, -0.3};
  HostState s;
  build_sheet(spec, s);
  IceMaterial ice;
  ice.density = 930;
  NumericsSettings num;
  auto p = make_params(ice, spec.diameter, num, s, w);
  auto st = make_stepper(backend_, s, p);
  st->step(static_cast<int>(4.0 / p.step.dt));
  st->download(s);
  const double r = 0.125, vol = 4.0 / 3.0 * M_PI * r * r * r;
  double sub = 0;
  for (const auto& x : s.x) sub += physics::sphere_cap_volume(r, 0.0 - (x.z - r));
  EXPECT_NEAR(sub / (s.size() * vol), 930.0 / 1035.0, 0.01 * 930.0 / 1035.0);
}

// A floating sheet in a current accelerates as the quadratic drag law predicts:
// M du/dt = 1/2 rho_w C_D A (U - u)^2  =>  u(t) = U t / (t + tau), tau = M / (1/2 rho_w C_D A U).
TEST_P(WaterTest, SheetInCurrentFollowsDragLaw) {
  WaterSettings w;
  w.enabled = true;
  w.density = 1035;
  w.drag_cd = 5.0;  // large, so that the test runs in seconds of simulated time
  const double U = 1.0, h = 0.5;
  w.current = {U, 0, 0};
  // Start at the equilibrium draft so that the wetted area is the floating one from t = 0.
  Floe f = make_floe(2.0, 2.0, h, w, -930.0 / 1035.0 * h);
  auto st = make_stepper(backend_, f.s, f.p);
  const double columns = static_cast<double>(f.s.size()) / f.layout.layers;
  const double area = columns * f.p.water.column_area;
  const double mass = f.s.size() * f.p.particle.mass;
  const double tau = mass / (0.5 * w.density * w.drag_cd * area * U);
  HostState s = f.s;
  double t = 0;
  for (double target : {1.0, 3.0, 10.0, 19.0}) {
    const int n = static_cast<int>((target * tau - t) / f.p.step.dt);
    st->step(n);
    t += n * f.p.step.dt;
    st->download(s);
    double u = 0;
    for (const auto& v : s.v) u += v.x;
    u /= s.size();
    const double expect = U * t / (t + tau);
    EXPECT_NEAR(u, expect, 0.05 * U) << "t/tau = " << t / tau;
  }
  double u = 0;
  for (const auto& v : s.v) u += v.x;
  EXPECT_NEAR(u / s.size(), U, 0.05 * U) << "after 19 tau the sheet moves with the current";
}

// The drive band moves at the drive speed (ramped up over 1 s); the sheet follows it through
// its bonds without breaking.
TEST_P(WaterTest, DriveBandPushesSheet) {
  WaterSettings w;
  w.enabled = true;
  w.density = 1035;
  Floe f = make_floe(4.0, 2.0, 0.5, w, -930.0 / 1035.0 * 0.5);
  mark_boundaries(f.spec, {0.5, 0.0}, 0, f.s);
  f.p.step.drive_velocity = {0.5, 0, 0};
  auto st = make_stepper(backend_, f.s, f.p);
  HostState s = f.s;
  auto com_x = [&] {
    double x = 0;
    int n = 0;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (!(s.flags[i] & kParticleDriven)) x += s.x[i].x, ++n;
    return x / n;
  };
  ASSERT_DOUBLE_EQ(f.p.step.drive_ramp, 1.0);
  st->step(static_cast<int>(1.4 / f.p.step.dt));  // ramped up over the first second
  st->download(s);
  const double x0 = com_x(), t0 = st->time();
  st->step(static_cast<int>(0.1 / f.p.step.dt));
  st->download(s);
  const double u = (com_x() - x0) / (st->time() - t0);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.flags[i] & kParticleDriven) {
      EXPECT_DOUBLE_EQ(s.v[i].x, 0.5);
    }
  EXPECT_NEAR(u, 0.5, 0.025) << "the undriven part of the bonded sheet follows the drive";
  EXPECT_EQ(s.count_bonds(physics::kBondBroken), 0u);
}

INSTANTIATE_TEST_SUITE_P(Backends, WaterTest, ::testing::Values("cpu", "cuda"),
                         [](const auto& info) { return info.param; });

namespace {
class LegTest : public WaterTest {};
}  // namespace

// Newton's third law through the structure: the impulse delivered to a leg (its sampled load
// summed over the steps) equals minus the ice's momentum change, within 1%.
TEST_P(LegTest, LegImpulseEqualsIceMomentumChange) {
  SheetSpec spec;
  HostState s = test_support::sheet(2.0, 2.0, 0.5, {-3.0, -1.0, -0.25}, 0.25, &spec);
  for (auto& v : s.v) v = {2.0, 0.3, 0.0};
  IceMaterial ice;
  ice.density = 930;
  ice.flexural_strength = 0.3e6;  // weak, so that the block also breaks
  NumericsSettings num = test_support::no_gravity();
  const auto p = make_params(ice, spec.diameter, num, s);
  StepperOptions o;
  LegSpec leg;
  leg.type = LegSpec::Type::kCylinder;
  leg.cylinder = {1.0, -5.0, 5.0};
  add_leg(o.structure, leg);
  o.sample_every = 1;
  auto st = make_stepper(backend_, s, p, o);
  const double m = p.particle.mass;
  Vec3 p0{0, 0, 0};
  for (const auto& v : s.v) p0 += m * v;
  st->step(static_cast<int>(2.0 / p.step.dt));
  HostState e = s;
  st->download(e);
  Vec3 p1{0, 0, 0};
  for (const auto& v : e.v) p1 += m * v;
  Vec3 impulse{0, 0, 0};
  double peak = 0;
  const auto samples = st->take_load_samples();
  ASSERT_EQ(samples.size(), static_cast<std::size_t>(2.0 / p.step.dt));
  for (const auto& smp : samples) {
    impulse += p.step.dt * smp.legs[0].force;
    peak = std::max(peak, physics::norm(smp.legs[0].force));
  }
  ASSERT_GT(peak, 0.0) << "the ice must hit the leg";
  EXPECT_NEAR(samples.back().legs[0].force.x, 0.0, 1e-9) << "contact must have ended";
  const Vec3 dp = p1 - p0;
  EXPECT_GT(physics::norm(dp), 0.05 * physics::norm(p0)) << "the leg should change the ice's momentum";
  EXPECT_LT(physics::norm(impulse + dp), 0.01 * physics::norm(dp))
      << "impulse (" << impulse.x << ", " << impulse.y << ", " << impulse.z << ") vs -dp (" << -dp.x << ", " << -dp.y
      << ", " << -dp.z << ")";
}

// The loads count every step, not a snapshot per interval: a block's impact on a leg, shorter
// than one load interval, is caught whole. With one interval over the run, the sample's own
// step carries no load (the contact has ended), yet its maximum equals the largest step load of
// the same run sampled every step, and its mean times the interval equals the impulse the ice
// lost (within 1%) and the step loads summed (within 1e-9).
TEST_P(LegTest, IntervalMeanAndMaximumCountEveryStep) {
  SheetSpec spec;
  HostState s = test_support::sheet(2.0, 2.0, 0.5, {-3.0, -1.0, -0.25}, 0.25, &spec);
  for (auto& v : s.v) v = {2.0, 0.3, 0.0};
  IceMaterial ice;
  ice.density = 930;
  ice.flexural_strength = 0.3e6;
  NumericsSettings num = test_support::no_gravity();
  const auto p = make_params(ice, spec.diameter, num, s);
  const int steps = static_cast<int>(2.0 / p.step.dt);
  auto run = [&](int every, Vec3* dp) {
    StepperOptions o;
    LegSpec leg;
    leg.type = LegSpec::Type::kCylinder;
    leg.cylinder = {1.0, -5.0, 5.0};
    add_leg(o.structure, leg);
    o.sample_every = every;
    auto st = make_stepper(backend_, s, p, o);
    st->step(steps);
    if (dp) {
      HostState e = s;
      st->download(e);
      *dp = {0, 0, 0};
      for (std::size_t i = 0; i < s.size(); ++i) *dp += p.particle.mass * (e.v[i] - s.v[i]);
    }
    return st->take_load_samples();
  };
  Vec3 dp;
  const std::vector<LoadSample> whole = run(steps, &dp);
  const std::vector<LoadSample> each = run(1, nullptr);
  ASSERT_EQ(whole.size(), 1u);
  ASSERT_EQ(each.size(), static_cast<std::size_t>(steps));
  const LegLoad& w = whole[0].legs[0];
  EXPECT_EQ(whole[0].steps, steps);
  EXPECT_EQ(w.force.x, 0.0) << "a snapshot at the interval's end misses the impact";
  double max_h = 0, max_fx = 0, min_fy = 0, max_shear = 0;
  Vec3 sum{0, 0, 0};
  for (const auto& e : each) {
    const LegLoad& l = e.legs[0];
    EXPECT_EQ(e.steps, 1);
    EXPECT_EQ(l.force.x, l.mean_force.x) << "an interval of one step is that step";
    max_h = std::max(max_h, std::hypot(l.force.x, l.force.y));
    max_fx = std::max(max_fx, l.force.x);
    min_fy = std::min(min_fy, l.force.y);
    max_shear = std::max(max_shear, e.rig.max_shear);
    sum += l.force;
  }
  ASSERT_GT(max_h, 0.0) << "the ice must hit the leg";
  EXPECT_NEAR(w.max_horizontal, max_h, 1e-9 * max_h);
  EXPECT_NEAR(w.max_force.x, max_fx, 1e-9 * max_h);
  EXPECT_NEAR(w.min_force.y, min_fy, 1e-9 * max_h);
  EXPECT_NEAR(whole[0].rig.max_shear, max_shear, 1e-9 * max_h) << "one leg: the base shear is its horizontal force";
  const double interval = steps * p.step.dt;
  const Vec3 impulse = interval * w.mean_force;
  EXPECT_LT(physics::norm(impulse - p.step.dt * sum), 1e-9 * physics::norm(impulse));
  EXPECT_GT(physics::norm(dp), 0.05 * physics::norm(p.particle.mass * s.size() * s.v[0]));
  EXPECT_LT(physics::norm(impulse + dp), 0.01 * physics::norm(dp))
      << "mean x interval (" << impulse.x << ", " << impulse.y << ") vs the ice's momentum loss (" << -dp.x << ", "
      << -dp.y << ")";
  EXPECT_GT(w.max_horizontal, 20.0 * std::hypot(w.mean_force.x, w.mean_force.y))
      << "the impact is short against the interval, so its peak stands far above the interval's mean";
}

// A compliant leg is a mass-spring-damper: under the ice's push it moves along its degree of
// freedom only, and its displacement is recorded with the loads.
// A 2 m sheet moving at 1 m/s onto a soft compliant cylinder (its only leg, `name`), searched
// `margin` from where it stands, after 1 s.
std::unique_ptr<Stepper> ice_on_a_soft_leg(Backend backend, const std::string& name, double margin) {
  SheetSpec spec;
  HostState s = test_support::sheet(2.0, 2.0, 0.5, {-2.6, -1.0, -0.25}, 0.25, &spec);
  for (auto& v : s.v) v = {1.0, 0.0, 0.0};
  IceMaterial ice;
  ice.density = 930;
  NumericsSettings num = test_support::no_gravity();
  const auto p = make_params(ice, spec.diameter, num, s);
  StepperOptions o;
  LegSpec leg;
  leg.name = name;
  leg.cylinder = {1.0, -5.0, 5.0};
  leg.compliant = {true, 2.0e3, 1.0e6, 0.05, {1, 0, 0}};
  add_leg(o.structure, leg);
  o.structure.search_margin = margin;
  o.sample_every = 10;
  auto st = make_stepper(backend, s, p, o);
  st->step(static_cast<int>(1.0 / p.step.dt));
  return st;
}

TEST_P(LegTest, CompliantLegMovesAlongItsDirection) {
  auto st = ice_on_a_soft_leg(backend_, "leg", 0.5);
  double umax = 0;
  for (const auto& smp : st->take_load_samples()) {
    umax = std::max(umax, smp.legs[0].offset.x);
    EXPECT_EQ(smp.legs[0].offset.y, 0.0);
    EXPECT_EQ(smp.legs[0].offset.z, 0.0);
  }
  EXPECT_GT(umax, 1e-4) << "the leg should yield to the ice";
  EXPECT_LT(umax, 0.5);
}

// A leg's contacts are found through buckets made where its members stood, padded by
// structure.search_margin: a leg that moves further (here the compliant leg above, yielding
// more than a margin of 10 um) would pass through particles unseen, so the run stops, naming
// the leg and the key, instead of missing contacts silently.
TEST_P(LegTest, LegMovedBeyondItsSearchMarginStopsTheRun) {
  auto st = ice_on_a_soft_leg(backend_, "soft", 1e-5);
  try {
    st->take_load_samples();
    FAIL() << "a leg moved beyond its search margin without a word";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'soft'"), std::string::npos) << m;
    EXPECT_NE(m.find("structure.search_margin"), std::string::npos) << m;
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, LegTest, ::testing::Values("cpu", "cuda"),
                         [](const auto& info) { return info.param; });

// Jamming counts: a floe that touches two legs at once is counted with its particles; once
// every bond has broken its particles are separate floes that touch one leg each, and none
// is counted. The zone between the legs holds exactly the particles whose centres lie in it.
TEST_P(LegTest, JamCountsFloesOnTwoLegsAndIceBetweenThem) {
  SheetSpec spec;
  HostState s = test_support::sheet(2.0, 1.0, 0.5, {-1.0, -0.5, -0.25}, 0.25, &spec);
  IceMaterial ice;
  ice.density = 930;
  NumericsSettings num = test_support::no_gravity();
  const auto p = make_params(ice, spec.diameter, num, s);
  double xmin = 1e9, xmax = -1e9;
  for (const auto& x : s.x) {
    xmin = std::min(xmin, x.x);
    xmax = std::max(xmax, x.x);
  }
  // Two cylinders of diameter 1 m whose surfaces just reach the sheet's end particles.
  StepperOptions o;
  for (double side : {-1.0, 1.0}) {
    LegSpec leg;
    leg.name = side < 0 ? "west" : "east";
    leg.cylinder = {1.0, -5.0, 5.0};
    leg.x = side < 0 ? xmin - p.particle.radius - 0.5 : xmax + p.particle.radius + 0.5;
    leg.y = 0.0;
    add_leg(o.structure, leg);
  }
  const auto zone = io::jam_zone(o.structure);
  ASSERT_EQ(zone.size(), 4u) << "two legs: the rectangle between their axes";
  std::size_t inside = 0;
  for (const auto& x : s.x)
    inside += std::abs(x.y) <= 0.5 && x.x > o.structure.legs[0].x && x.x < o.structure.legs[1].x;
  {
    auto st = make_stepper(backend_, s, p, o);
    const JamStats j = st->jam_stats(zone, 0.25 * p.particle.radius);
    EXPECT_EQ(j.floes_on_legs, 1);
    EXPECT_EQ(j.jam_particles, static_cast<long long>(s.size()));
    EXPECT_EQ(j.largest_jam, static_cast<long long>(s.size()));
    EXPECT_EQ(j.zone_particles, static_cast<long long>(inside));
    EXPECT_EQ(j.zone_broken, 0);
    // The film highlights the jammed floe: every particle's radius is packed negated.
    std::vector<float> pos, key, bonds;
    st->pack_render_host(pos, key, bonds, {0, 0, 0}, render_contract::ColorMode::kBondState, 0.f);
    for (std::size_t i = 0; i < s.size(); ++i) ASSERT_LT(pos[4 * i + 3], 0.f) << "particle " << i;
  }
  HostState broken = s;
  for (auto& b : broken.bond_state) b.status = physics::kBondBroken;
  auto st = make_stepper(backend_, broken, p, o);
  const JamStats j = st->jam_stats(zone, 0.25 * p.particle.radius);
  EXPECT_EQ(j.floes_on_legs, 0);
  EXPECT_EQ(j.jam_particles, 0);
  EXPECT_EQ(j.zone_particles, static_cast<long long>(inside));
  EXPECT_EQ(j.zone_broken, static_cast<long long>(inside));
  // Floes of one particle each touch one leg at most: none is highlighted.
  std::vector<float> pos, key, bonds;
  st->pack_render_host(pos, key, bonds, {0, 0, 0}, render_contract::ColorMode::kBondState, 0.f);
  for (std::size_t i = 0; i < broken.size(); ++i) ASSERT_GT(pos[4 * i + 3], 0.f) << "particle " << i;
}
