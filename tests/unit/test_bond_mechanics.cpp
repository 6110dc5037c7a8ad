// Claims about a bonded pair and an unbonded contact, with the parameters make_params gives
// a scene's ice (docs/model.md, "Bonds in compression", "Bond damping", "Contacts"):
// - a contact never pulls: while its spheres separate faster than the spring pushes, the
//   normal force is zero, and so is friction (capped by the clipped force);
// - a bonded pair pushed together at constant speed through compressive failure and beyond
//   sees its force change by no more than one step of the contact spring, k_c v dt, plus a
//   quarter of it for the dashpot passing from the bond's to the contact's as the bond
//   softens, at every step, the break included (the unclipped switch to the contact at the
//   break used to step the force by about 1.5 F_max);
// - a sphere thrown at a fixed, bonded partner (no damping) crushes the bond and leaves with
//   no more kinetic energy than it brought (0.1% for the integrator);
// - each spring of an intact bond with damping ratio zeta decays a free pair's vibration at
//   that ratio (logarithmic decrement 2 pi zeta / sqrt(1 - zeta^2)) within 10%, for the
//   normal, bending and twist modes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/core/material.h"
#include "sim/physics/bond_law.h"
#include "sim/physics/contact_law.h"

using namespace icedem;
using physics::Kin;
using physics::Vec3;

namespace {
constexpr double kD = 0.25;  // particle diameter, m

physics::SimParams pair_params(const IceMaterial& ice) {
  HostState s;
  s.add_particle({0, 0, 0});
  s.add_particle({kD, 0, 0});
  NumericsSettings num;
  num.gravity = {0, 0, 0};
  return make_params(ice, kD, num, s);
}

// One step of the pair's bond (or its contact once broken), as the kernels do it.
physics::BondForce pair_force(const physics::SimParams& p, physics::BondState& st, const Kin& a, const Kin& b) {
  if (st.status != physics::kBondBroken) {
    const physics::BondForce f = physics::bond_update(p.bond, kD, st, a, b, p.step.dt);
    if (st.status != physics::kBondBroken) return f;
    st.shear = {0.f, 0.f, 0.f};
  }
  return physics::contact_update(p.contact, 0.5 * kD, st.shear, a, b, p.step.dt);
}
}  // namespace

TEST(ContactLaw, NeverPullsAndFrictionIsCappedByTheClippedForce) {
  const physics::SimParams p = pair_params(IceMaterial{});
  // Overlap 0.01 mm, separating at 2 m/s with a sideways slip: the dashpot exceeds the spring.
  const double ov = 1e-5, vn = 2.0;
  ASSERT_GT(p.contact.damp_n * vn, p.contact.kn * ov);
  physics::Vec3f spring{1e-4f, 0.f, 0.f};
  const Kin a{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, b{{0, 0, kD - ov}, {0.5, 0, vn}, {0, 0, 0}};
  const physics::BondForce f = physics::contact_update(p.contact, 0.5 * kD, spring, a, b, p.step.dt);
  EXPECT_EQ(f.force_i.z, 0.f) << "a separating contact pulled";
  EXPECT_EQ(f.force_i.x, 0.f) << "friction acted with no normal force";
  EXPECT_EQ(spring.x, 0.f);
  // Closing, the same contact pushes i away from j.
  const Kin c{{0, 0, kD - ov}, {0, 0, -0.1}, {0, 0, 0}};
  const physics::BondForce g = physics::contact_update(p.contact, 0.5 * kD, spring, a, c, p.step.dt);
  EXPECT_LT(g.force_i.z, 0.f);
}

TEST(BondMechanics, CompressionToFailureHasNoForceJump) {
  IceMaterial ice;
  ice.compressive_factor = 0.1;  // fails at an overlap of 0.15 * 2 MPa D / E = 7.5e-5 m
  const physics::SimParams p = pair_params(ice);
  const double v = 0.05, dt = p.step.dt;
  physics::BondState st{};
  std::vector<double> fn;
  bool broke = false;
  for (int k = 0; k < 200000 && fn.size() < 400000; ++k) {
    const double gap = kD - v * dt * (k + 1);
    const Kin a{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, b{{gap, 0, 0}, {-v, 0, 0}, {0, 0, 0}};
    fn.push_back(pair_force(p, st, a, b).force_i.x);
    if (st.status == physics::kBondBroken) broke = true;
    if (broke && kD - gap > 4 * 1.5 * p.bond.sigma_c / p.bond.kn) break;
  }
  ASSERT_TRUE(broke);
  const double bound = 1.25 * p.contact.kn * v * dt;
  double worst = 0;
  for (std::size_t k = 1; k < fn.size(); ++k) worst = std::max(worst, std::fabs(fn[k] - fn[k - 1]));
  EXPECT_LE(worst, bound) << "largest step change of the pair's force, N";
}

TEST(BondMechanics, CrushedPairLeavesWithNoMoreEnergyThanItBrought) {
  IceMaterial ice;
  ice.restitution = 1.0;  // no contact damping
  ice.bond_damping_ratio = 0.0;
  ice.compressive_factor = 0.1;
  const physics::SimParams p = pair_params(ice);
  const double m = p.particle.mass, dt = 0.1 * p.step.dt;
  // Brings three times the energy the bond's crushing overlap holds in the contact spring.
  const double ov_break = 1.5 * p.bond.sigma_c / p.bond.kn;
  const double ke0 = 3.0 * 0.5 * p.contact.kn * ov_break * ov_break;
  const double v0 = std::sqrt(2 * ke0 / m);
  physics::BondState st{};
  const Kin a{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  Kin b{{kD, 0, 0}, {-v0, 0, 0}, {0, 0, 0}};
  physics::SimParams q = p;
  q.step.dt = dt;
  double f = 0;
  for (int k = 0; k < 1000000; ++k) {
    b.v.x += 0.5 * dt * f / m;
    b.x.x += dt * b.v.x;
    f = -pair_force(q, st, a, b).force_i.x;  // the force on j
    b.v.x += 0.5 * dt * f / m;
    if (b.x.x > kD * 1.001 && b.v.x > 0) break;
  }
  ASSERT_EQ(st.status, physics::kBondBroken);
  ASSERT_GT(b.v.x, 0);
  EXPECT_LE(0.5 * m * b.v.x * b.v.x, 1.001 * ke0) << "kinetic energy out / in";
}

namespace {
// Logarithmic decrement of successive positive peaks of a sampled signal.
double log_decrement(const std::vector<double>& s) {
  std::vector<double> peaks;
  for (std::size_t k = 1; k + 1 < s.size(); ++k)
    if (s[k] > s[k - 1] && s[k] >= s[k + 1] && s[k] > 0) peaks.push_back(s[k]);
  if (peaks.size() < 4) return NAN;
  return std::log(peaks[0] / peaks[3]) / 3.0;
}

enum Mode { kNormal, kBending, kTwist };

// A free pair released from a small deformation in one mode; returns that mode's coordinate.
std::vector<double> free_pair(const physics::SimParams& p, Mode mode) {
  const double m = p.particle.mass, I = p.particle.inertia, dt = 0.25 * p.step.dt;
  physics::BondState st{};
  Kin a{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, b{{kD, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  const double w0 = 1e-3;
  if (mode == kNormal) a.v.x = -1e-4, b.v.x = 1e-4;
  if (mode == kBending) a.w.y = -w0, b.w.y = w0;
  if (mode == kTwist) a.w.x = -w0, b.w.x = w0;
  physics::BondForce f{};
  std::vector<double> out;
  for (int k = 0; k < 20000; ++k) {
    auto kick = [&](Kin& k_, physics::Vec3f force, physics::Vec3f torque) {
      k_.v = k_.v + (0.5 * dt / m) * to_d(force);
      k_.w = k_.w + (0.5 * dt / I) * to_d(torque);
    };
    kick(a, f.force_i, f.torque_i);
    kick(b, -1.f * f.force_i, f.torque_j);
    a.x = a.x + dt * a.v;
    b.x = b.x + dt * b.v;
    f = physics::bond_update(p.bond, kD, st, a, b, dt);
    kick(a, f.force_i, f.torque_i);
    kick(b, -1.f * f.force_i, f.torque_j);
    out.push_back(mode == kNormal ? b.x.x - a.x.x - kD : mode == kBending ? st.bend.y : st.twist);
  }
  EXPECT_EQ(st.status, physics::kBondIntact);
  return out;
}
}  // namespace

TEST(BondDamping, FreePairDecaysAtTheSetRatio) {
  for (double zeta : {0.02, 0.05, 0.2}) {
    IceMaterial ice;
    ice.bond_damping_ratio = zeta;
    ice.flexural_strength = ice.compressive_strength = 1e12;  // stays intact
    const physics::SimParams p = pair_params(ice);
    for (Mode mode : {kNormal, kBending, kTwist}) {
      const double delta = log_decrement(free_pair(p, mode));
      const double measured = delta / std::sqrt(4 * M_PI * M_PI + delta * delta);
      EXPECT_NEAR(measured, zeta, 0.1 * zeta) << "mode " << mode << " zeta " << zeta;
    }
  }
}

// The default bond damping ratio (5% of critical) gives each spring's dashpot
// c = 2 zeta sqrt(k m_eff), and the stable step keeps the spin damping C_rot dt / I <= 1.
TEST(BondDamping, DefaultDashpotsAndStableStep) {
  IceMaterial ice;
  EXPECT_EQ(ice.bond_damping_ratio, 0.05);
  physics::SimParams p = pair_params(ice);
  EXPECT_NEAR(p.bond.damp_n, 2 * 0.05 * std::sqrt(p.bond.kn * p.bond.area * 0.5 * p.particle.mass),
              1e-9 * p.bond.damp_n);
  EXPECT_LE(rotational_damping_rate(p) * p.step.dt, 1.0);
  ice.bond_damping_ratio = 1.0;  // heavily damped: the step shrinks to keep the spin damping stable
  p = pair_params(ice);
  EXPECT_NEAR(rotational_damping_rate(p) * p.step.dt, 1.0, 1e-9);
}
