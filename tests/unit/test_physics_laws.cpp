// Each law of sim/physics called directly, not through a stepper:
// - a single intact bond resists a relative rotation about an axis normal to it with the
//   bending stiffness k_n I and about its axis with the twist stiffness k_s J (N m/rad), with
//   equal and opposite torques on its ends and no force;
// - the ice-steel contact (steel_contact) pushes along the normal with k_n overlap - c_n v_n,
//   never pulls, caps friction at mu F_n against the sliding direction and is viscous below
//   the cap; a sphere dropped on the wall with structure_contact_params bounces with the ice's
//   restitution within 2% (its damping is that of the clipped spring-dashpot); past the
//   crushing force it holds that force, unloads elastically from the crushed depth and so
//   returns only cap^2 / (2 k_n) of the work (a thrown sphere's rebound energy);
// - velocity Verlet (half_kick, drift) keeps a linear spring's energy within (w dt)^2 / 4 of
//   its start over one period and closes the orbit to within (w dt)^2; fixed, driven and
//   held-z particles obey their flags;
// - a float is held to a double bound in single precision without changing a verdict:
//   x >= t exactly when x >= float_at_least(t), for bounds that are and are not floats and
//   for the floats next to them (the bond law's break test and the pulverised test use it);
// - a bond of strength share s (a freeze bond) reaches its critical opening at s of the
//   intact bond's, with the same stiffness: same force at the same opening, its mode ratio
//   1/s of the intact one's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/core/material.h"
#include "sim/physics/bond_law.h"
#include "sim/physics/body_forces.h"
#include "sim/physics/compliant_leg.h"
#include "sim/physics/contact_law.h"
#include "sim/physics/integrator.h"
#include "sim/physics/structure_contact.h"

using namespace icedem;
using physics::Kin;
using physics::Vec3;

namespace {
physics::BondParams strong_bond() {
  physics::BondParams p{};
  p.kn = 4e9;
  p.ks = p.kn / (2.0 * 1.33);
  p.radius = 0.125;
  p.area = M_PI * p.radius * p.radius;
  p.inertia = 0.25 * M_PI * std::pow(p.radius, 4);
  p.polar = 0.5 * M_PI * std::pow(p.radius, 4);
  p.sigma_t = p.sigma_c = p.tau = 1e12;  // stays intact
  p.soft_ratio = 1.5;
  return p;
}
}  // namespace

TEST(BondLaw, BendingStiffnessOfOneBondIsKnI) {
  const physics::BondParams p = strong_bond();
  const double L = 0.25, w = 0.2, dt = 1e-3;  // a relative rotation of 2e-4 rad about y
  physics::BondState s{};
  // Equal and opposite spins: no velocity at the bond's midpoint, only relative rotation.
  const Kin a{{0, 0, 0}, {0, 0, 0}, {0, -0.5 * w, 0}}, b{{L, 0, 0}, {0, 0, 0}, {0, 0.5 * w, 0}};
  const physics::BondForce f = physics::bond_update(p, L, s, a, b, dt);
  const double theta = w * dt;
  EXPECT_NEAR(f.torque_i.y, p.kn * p.inertia * theta, 1e-5 * p.kn * p.inertia * theta);
  EXPECT_FLOAT_EQ(f.torque_j.y, -f.torque_i.y);
  EXPECT_EQ(f.torque_i.x, 0.f);
  EXPECT_EQ(f.force_i.x, 0.f);
  EXPECT_EQ(f.force_i.z, 0.f);
  EXPECT_EQ(s.status, physics::kBondIntact);
}

TEST(BondLaw, TwistStiffnessOfOneBondIsKsJ) {
  const physics::BondParams p = strong_bond();
  const double L = 0.25, w = 0.2, dt = 1e-3;
  physics::BondState s{};
  const Kin a{{0, 0, 0}, {0, 0, 0}, {-0.5 * w, 0, 0}}, b{{L, 0, 0}, {0, 0, 0}, {0.5 * w, 0, 0}};
  const physics::BondForce f = physics::bond_update(p, L, s, a, b, dt);
  const double theta = w * dt;
  EXPECT_NEAR(f.torque_i.x, p.ks * p.polar * theta, 1e-5 * p.ks * p.polar * theta);
  EXPECT_FLOAT_EQ(f.torque_j.x, -f.torque_i.x);
  EXPECT_EQ(f.torque_i.y, 0.f);
  EXPECT_EQ(f.torque_i.z, 0.f);
}

TEST(BondLaw, StrengthShareScalesTheCriticalOpeningNotTheStiffness) {
  physics::BondParams p = strong_bond();
  p.sigma_t = 1e6;                                                     // Pa: delta_crit = sigma_t / kn = 0.25 mm
  const double L = 0.25, dt = 1e-3, opening = 0.5 * p.sigma_t / p.kn;  // half the intact bond's critical opening
  const Kin a{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, b{{L + opening, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  physics::BondState intact{}, freeze{};
  const physics::BondForce fi = physics::bond_update(p, L, intact, a, b, dt, 0.f, 1.f);
  const physics::BondForce ff = physics::bond_update(p, L, freeze, a, b, dt, 0.f, 0.75f);
  EXPECT_NEAR(intact.r_max, 0.5, 1e-4);
  EXPECT_NEAR(freeze.r_max, 0.5 / 0.75, 1e-4);
  EXPECT_EQ(intact.status, physics::kBondIntact);
  EXPECT_EQ(freeze.status, physics::kBondIntact);
  EXPECT_FLOAT_EQ(ff.force_i.x, fi.force_i.x);  // the same spring below either strength
  // At a share of 0.25 the same opening is twice the freeze bond's critical one: past delta_f
  // = 1.5 delta_crit, it breaks, where the intact bond holds.
  physics::BondState weak{};
  physics::bond_update(p, L, weak, a, b, dt, 0.f, 0.25f);
  EXPECT_EQ(weak.status, physics::kBondBroken);
}

namespace {
physics::StructureParams steel() {
  physics::StructureParams sp{};
  sp.kn = 1e8;
  sp.damp_n = 1e4;
  sp.damp_t = 1e4;
  sp.friction = 0.1;
  return sp;
}
physics::MemberHit wall_hit(double overlap) {  // a wall below the sphere, normal +z
  return {physics::kSideContact, overlap, {0, 0, 1}, {0, 0, 0}};
}
}  // namespace

TEST(SteelContact, NormalSpringDashpotAndNoPull) {
  const physics::StructureParams sp = steel();
  float crush = 0.f;  // no crushing limit (crush_force 0): stays 0
  const double r = 0.125, d = 1e-3;
  const auto rest =
      physics::steel_contact(sp, r, wall_hit(d), Kin{{0, 0, r - d}, {0, 0, 0}, {0, 0, 0}}, {0, 0, 0}, crush);
  EXPECT_DOUBLE_EQ(rest.force.z, sp.kn * d);
  const auto in =
      physics::steel_contact(sp, r, wall_hit(d), Kin{{0, 0, r - d}, {0, 0, -2}, {0, 0, 0}}, {0, 0, 0}, crush);
  EXPECT_DOUBLE_EQ(in.force.z, sp.kn * d + 2 * sp.damp_n);
  // Leaving faster than the spring pushes: the dashpot would pull; the wall does not.
  const auto out =
      physics::steel_contact(sp, r, wall_hit(d), Kin{{0, 0, r - d}, {0, 0, 50}, {0, 0, 0}}, {0, 0, 0}, crush);
  EXPECT_EQ(out.force.z, 0.0);
  EXPECT_EQ(out.force.x, 0.0);
  // A wall moving with the sphere: no dashpot force.
  const auto along =
      physics::steel_contact(sp, r, wall_hit(d), Kin{{0, 0, r - d}, {0, 0, -2}, {0, 0, 0}}, {0, 0, -2}, crush);
  EXPECT_DOUBLE_EQ(along.force.z, sp.kn * d);
}

TEST(SteelContact, FrictionCappedAtMuFnAndViscousBelow) {
  const physics::StructureParams sp = steel();
  float crush = 0.f;
  const double r = 0.125, d = 1e-3;
  const double fn = sp.kn * d;
  const auto fast =
      physics::steel_contact(sp, r, wall_hit(d), Kin{{0, 0, r - d}, {3, 0, 0}, {0, 0, 0}}, {0, 0, 0}, crush);
  EXPECT_NEAR(fast.force.x, -sp.friction * fn, 1e-9 * fn);
  // The friction acts at the contact point, -r n from the centre: torque r x F about y.
  EXPECT_NEAR(fast.torque.y, r * sp.friction * fn, 1e-9 * fn);
  const double v = 1e-3;  // c_t v = 10 N < mu F_n = 1e4 N
  const auto slow =
      physics::steel_contact(sp, r, wall_hit(d), Kin{{0, 0, r - d}, {0, v, 0}, {0, 0, 0}}, {0, 0, 0}, crush);
  EXPECT_NEAR(slow.force.y, -sp.damp_t * v, 1e-12);
}

TEST(SteelContact, BounceHasTheIceRestitution) {
  IceMaterial ice;  // restitution 0.5
  NumericsSettings num;
  num.gravity = {0, 0, 0};
  HostState s;
  s.add_particle({0, 0, 0});
  const physics::SimParams p = make_params(ice, 0.25, num, s);
  const physics::StructureParams sp = structure_contact_params(p, 0.0);
  float crush = 0.f;
  const double m = p.particle.mass, r = p.particle.radius, dt = 0.02 * std::sqrt(m / sp.kn);
  Vec3 x{0, 0, r}, v{0, 0, -1}, w{0, 0, 0};
  Vec3 f{0, 0, 0}, t{0, 0, 0};
  for (int k = 0; k < 100000 && !(x.z > r && v.z > 0); ++k) {
    physics::half_kick(0, v, w, f, t, 0.5 * dt / m, 0.5 * dt / p.particle.inertia, {});
    physics::drift(x, v, dt);
    const double overlap = r - x.z;
    const auto c = overlap > 0 ? physics::steel_contact(sp, r, wall_hit(overlap), Kin{x, v, w}, {0, 0, 0}, crush)
                               : physics::SteelContact{{0, 0, 0}, {0, 0, 0}, 0.f};
    f = c.force;
    physics::half_kick(0, v, w, f, t, 0.5 * dt / m, 0.5 * dt / p.particle.inertia, {});
  }
  EXPECT_NEAR(v.z, 0.5, 0.01) << "rebound speed over impact speed";
}

// Crushing (docs/model.md, "Crushing"), on steel: pressed quasi-statically past the crushing
// force, the contact holds exactly that force while the particle's crushed depth grows by the
// extra overlap, and unloads along the elastic line from the crushed depth, so it gives back
// only cap^2 / (2 k_n) of the work done on it. Crushed through its radius, the particle no
// longer touches the steel.
TEST(SteelContact, CrushingCapsTheForceAndUnloadsElastically) {
  physics::StructureParams sp = steel();
  sp.damp_n = 0;
  sp.crush_force = 5e4;  // yields at 0.5 mm
  const double r = 0.125, yield = sp.crush_force / sp.kn;
  float crush = 0.f;
  auto press = [&](double d) {  // one step at overlap d; the kick then adds the crushing asked for
    const auto c =
        physics::steel_contact(sp, r, wall_hit(d), Kin{{0, 0, r - d}, {0, 0, 0}, {0, 0, 0}}, {0, 0, 0}, crush);
    crush = std::min(static_cast<float>(physics::kMaxCrush * r), crush + c.crush);
    return c.force.z;
  };
  double work_in = 0, work_out = 0, largest = 0, prev_f = 0;
  const int n = 3000;
  for (int k = 1; k <= n; ++k) {  // loading to 3 mm
    const double f = press(3e-3 * k / n);
    work_in += 0.5 * (prev_f + f) * 3e-3 / n;
    prev_f = f;
    largest = std::max(largest, f);
  }
  EXPECT_LE(largest, sp.crush_force * (1 + 1e-12));
  EXPECT_NEAR(prev_f, sp.crush_force, 1e-6 * sp.crush_force);
  EXPECT_NEAR(crush, 3e-3 - yield, 1e-7) << "crushed depth = overlap beyond the yield overlap";
  const float at_top = crush;
  EXPECT_NEAR(press(2.8e-3), sp.kn * (2.8e-3 - at_top), 1e-3 * sp.crush_force) << "unloads along the elastic line";
  for (int k = n - 1; k >= 0; --k) {  // unloading to 0
    const double f = press(3e-3 * k / n);
    work_out += 0.5 * (prev_f + f) * 3e-3 / n;
    prev_f = f;
  }
  EXPECT_EQ(crush, at_top) << "the crushed depth never shrinks";
  const double stored = sp.crush_force * yield / 2;  // cap^2 / (2 k_n) = 12.5 J
  EXPECT_NEAR(work_out, stored, 0.02 * stored);
  EXPECT_NEAR(work_in, sp.crush_force * (3e-3 - yield / 2), 0.01 * work_in);
  // Crushed through: pulverised, no contact.
  EXPECT_NEAR(press(0.2), sp.crush_force, 1e-6 * sp.crush_force);
  EXPECT_FLOAT_EQ(crush, static_cast<float>(physics::kMaxCrush * r));
  EXPECT_EQ(press(0.2), 0.0);
}

// A sphere thrown at the wall with no damping: elastic contact returns its speed; with the
// crushing limit it leaves with the stored energy cap^2 / (2 k_n) at most (here 12.5 of 125 J).
TEST(SteelContact, CrushedSphereReboundsWithTheStoredEnergyOnly) {
  for (const double cap : {0.0, 5e4}) {
    physics::StructureParams sp = steel();
    sp.damp_n = 0;
    sp.crush_force = cap;
    const double m = 10, r = 0.125, dt = 0.01 * std::sqrt(m / sp.kn);
    float crush = 0.f;
    Vec3 x{0, 0, r}, v{0, 0, -5}, w{0, 0, 0}, f{0, 0, 0};
    for (int k = 0; k < 1000000 && !(x.z > r && v.z > 0); ++k) {
      physics::half_kick(0, v, w, f, {0, 0, 0}, 0.5 * dt / m, 0, {});
      physics::drift(x, v, dt);
      const double overlap = r - x.z;
      f = {0, 0, 0};
      if (overlap > 0) {
        const auto c = physics::steel_contact(sp, r, wall_hit(overlap), Kin{x, v, w}, {0, 0, 0}, crush);
        f = c.force;
        crush += c.crush;
      }
      physics::half_kick(0, v, w, f, {0, 0, 0}, 0.5 * dt / m, 0, {});
    }
    const double out = 0.5 * m * v.z * v.z;
    if (cap == 0)
      EXPECT_NEAR(out, 125.0, 0.5) << "no crushing limit: elastic";
    else
      EXPECT_NEAR(out, cap * cap / (2 * sp.kn), 0.02 * cap * cap / (2 * sp.kn)) << "crushed: the stored energy only";
  }
}

// The same law between two ice particles (contact_update): a pair pressed together past the
// crushing force holds that force, each particle's crushed depth takes half the excess, and
// the pair then touches at 2R minus the two depths.
TEST(ContactLaw, CrushingCapsThePairForceAndSplitsTheDepth) {
  physics::ContactParams cp{};
  cp.kn = 2e8;
  cp.kt = 1e8;
  cp.friction = 0.3;
  cp.crush_force = 1e5;  // yields at 0.5 mm
  const double r = 0.125;
  float ci = 0.f, cj = 0.f;
  double largest = 0;
  physics::Vec3f h{0.f, 0.f, 0.f};
  for (int k = 1; k <= 2000; ++k) {  // closing to 2 mm of overlap
    const double d = 2e-3 * k / 2000;
    const auto out = physics::contact_update(cp, r, h, Kin{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}},
                                             Kin{{2 * r - d, 0, 0}, {0, 0, 0}, {0, 0, 0}}, 1e-5, ci + cj);
    largest = std::max(largest, -static_cast<double>(out.force_i.x));
    ci += out.crush;
    cj += out.crush;
  }
  EXPECT_LE(largest, cp.crush_force * (1 + 1e-6));
  EXPECT_NEAR(ci + cj, 2e-3 - cp.crush_force / cp.kn, 1e-7);
  EXPECT_EQ(ci, cj);
  // Apart by more than 2R - crushed: no contact; closer: the spring on the overlap beyond.
  const auto gap = physics::contact_update(cp, r, h, Kin{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}},
                                           Kin{{2 * r - (ci + cj) + 1e-5, 0, 0}, {0, 0, 0}, {0, 0, 0}}, 1e-5, ci + cj);
  EXPECT_EQ(gap.force_i.x, 0.f);
  const auto touch =
      physics::contact_update(cp, r, h, Kin{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}},
                              Kin{{2 * r - (ci + cj) - 1e-4, 0, 0}, {0, 0, 0}, {0, 0, 0}}, 1e-5, ci + cj);
  EXPECT_NEAR(-touch.force_i.x, cp.kn * 1e-4, 1e-3 * cp.kn * 1e-4);
}

TEST(FloatBound, FloatAtLeastKeepsEveryComparison) {
  std::vector<double> bounds = {1.5, 1.0, 0.125 * (1.0 - 1e-6), 0.25 * (1.0 - 1e-6), 1.0 / 3.0, 1e-7, 7.3e4};
  for (int k = 1; k < 200; ++k) bounds.push_back(std::ldexp(1.0 + k * 0.0123456789, (k % 40) - 20));
  int checked = 0;
  for (double t : bounds) {
    const float b = physics::float_at_least(t);
    ASSERT_GE(static_cast<double>(b), t) << t;
    ASSERT_LT(static_cast<double>(std::nextafter(b, 0.f)), t) << t;  // the smallest such float
    const float c = static_cast<float>(t);
    for (float x : {c, std::nextafter(c, 0.f), std::nextafter(c, 1e30f), b, std::nextafter(b, 0.f)}) {
      EXPECT_EQ(static_cast<double>(x) >= t, x >= b) << "x " << x << " t " << t;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 5 * static_cast<int>(bounds.size()));
  // The pulverised test in both forms, at the bound of a 0.125 m particle.
  const float at = physics::pulverised_depth(0.125);
  EXPECT_TRUE(physics::pulverised(at, 0.125));
  EXPECT_FALSE(physics::pulverised(std::nextafter(at, 0.f), 0.125));
}

TEST(Integrator, SpringEnergyOverOnePeriod) {
  const double m = 2.0, k = 800.0, omega = std::sqrt(k / m), dt = 2 * M_PI / omega / 100;
  Vec3 x{0.1, 0, 0}, v{0, 0, 0}, w{0, 0, 0};
  Vec3 f = -k * x;
  const double e0 = 0.5 * k * 0.01;
  double worst = 0;
  for (int s = 0; s < 100; ++s) {
    physics::half_kick(physics::kParticleFree, v, w, f, {0, 0, 0}, 0.5 * dt / m, 0, {});
    physics::drift(x, v, dt);
    f = -k * x;
    physics::half_kick(physics::kParticleFree, v, w, f, {0, 0, 0}, 0.5 * dt / m, 0, {});
    const double e = 0.5 * m * physics::norm2(v) + 0.5 * k * physics::norm2(x);
    worst = std::max(worst, std::fabs(e - e0) / e0);
  }
  const double wdt2 = (omega * dt) * (omega * dt);
  EXPECT_LT(worst, 0.25 * wdt2);
  EXPECT_GT(worst, 0.0);
  EXPECT_NEAR(x.x, 0.1, 0.1 * wdt2);
}

TEST(Integrator, FlagsHoldFixedDrivenAndVerticalMotion) {
  const Vec3 f{10, 10, 10}, drive{0.5, -0.25, 0};
  Vec3 v{1, 1, 1}, w{0, 0, 0};
  physics::half_kick(physics::kParticleFixed, v, w, f, f, 0.1, 0.1, drive);
  EXPECT_EQ(v.x, 1.0);
  EXPECT_EQ(w.x, 0.0);
  physics::half_kick(physics::kParticleDriven, v, w, f, f, 0.1, 0.1, drive);
  EXPECT_EQ(v.x, 0.5);
  EXPECT_EQ(v.y, -0.25);
  EXPECT_EQ(v.z, 2.0);  // vertical motion free
  physics::half_kick(physics::kParticleHeldZ, v, w, f, f, 0.1, 0.1, drive);
  EXPECT_EQ(v.z, 2.0);
  EXPECT_EQ(v.x, 1.5);
}

TEST(BodyForces, EdgeSpringAndCompliantLeg) {
  // A quarter share of a band of 1e6 N/m: k = 2.5e5 N/m, c = 2 zeta sqrt(k m).
  const Vec3 n{0, -0.25, 0};
  const double zeta = 0.5, m = 10;
  const Vec3 f = physics::edge_spring_force({0, -0.01, 0}, {0, -0.5, 0}, {0, 0, 0}, n, 1e6, zeta, m);
  EXPECT_NEAR(f.y, 2.5e5 * 0.01 + 2 * zeta * std::sqrt(2.5e5 * m) * 0.5, 1e-9);
  EXPECT_EQ(f.x, 0.0);
  EXPECT_FALSE(physics::has_edge_spring({0, 0, 0}));
  // A leg released from rest under a constant force settles at F/k (critically damped).
  const double k = 1e6, mass = 1e4;
  const physics::LegDynamics d{mass, k, 2.0 * std::sqrt(k * mass), {1, 0, 0}, physics::kLegCompliant, {0, 0, 0}, 0.0};
  Vec3 u{0, 0, 0}, ud{0, 0, 0};
  const double F[3] = {1e4, 5e3, 0};
  for (int s = 0; s < 20000; ++s) physics::advance_leg(d, F, u, ud, 1e-4);
  EXPECT_NEAR(u.x, F[0] / k, 1e-6);
  EXPECT_EQ(u.y, 0.0);  // motion only along its direction
  // With a preload P along its direction it settles where the spring holds F + P (the shear
  // box's platen: a preload that the ice's push balances).
  physics::LegDynamics p = d;
  p.preload = 3e4;
  Vec3 up{0, 0, 0}, udp{0, 0, 0};
  for (int s = 0; s < 20000; ++s) physics::advance_leg(p, F, up, udp, 1e-4);
  EXPECT_NEAR(up.x, (F[0] + p.preload) / k, 1e-6);
}
