// Claims about leg geometry: the contact functions against a brute-force closest-point
// search, and the truss generator against its parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sim/core/structure.h"
#include "sim/physics/structure_contact.h"

using namespace icedem;
using namespace icedem::physics;

namespace {

// Brute force: the solid of revolution's meridional outline (side, base, top) sampled at
// 4000 points a segment, each minimum refined by golden-section search.
struct Closest {
  double dist;
  Vec3 point;
};

Closest brute_closest(Vec3 A, Vec3 B, double r0, double r1, Vec3 P) {
  const Vec3 AB = B - A;
  const double L = norm(AB);
  const Vec3 e = (1.0 / L) * AB;
  const double t = dot(P - A, e);
  Vec3 radial = (P - A) - t * e;
  const double rho = norm(radial);
  const Vec3 er = (1.0 / rho) * radial;
  const double seg[3][4] = {{r0, 0, r1, L}, {0, 0, r0, 0}, {0, L, r1, L}};
  double best = 1e300, br = 0, bt = 0;
  for (const auto& s : seg) {
    auto d2 = [&](double u) {
      const double cr = s[0] + u * (s[2] - s[0]), ct = s[1] + u * (s[3] - s[1]);
      return (cr - rho) * (cr - rho) + (ct - t) * (ct - t);
    };
    int kbest = 0;
    double vbest = 1e300;
    const int n = 4000;
    for (int k = 0; k <= n; ++k)
      if (d2(double(k) / n) < vbest) vbest = d2(double(k) / n), kbest = k;
    double a = std::max(0.0, (kbest - 1.0) / n), b = std::min(1.0, (kbest + 1.0) / n);
    const double g = (std::sqrt(5.0) - 1) / 2;
    for (int it = 0; it < 100; ++it) {
      const double c = b - g * (b - a), d = a + g * (b - a);
      if (d2(c) < d2(d))
        b = d;
      else
        a = c;
    }
    const double u = 0.5 * (a + b);
    if (d2(u) < best) {
      best = d2(u);
      br = s[0] + u * (s[2] - s[0]);
      bt = s[1] + u * (s[3] - s[1]);
    }
  }
  return {std::sqrt(best), A + bt * e + br * er};
}

bool inside_solid(Vec3 A, Vec3 B, double r0, double r1, Vec3 P) {
  const Vec3 e = (1.0 / norm(B - A)) * (B - A);
  const double t = dot(P - A, e), L = norm(B - A);
  const double rho = norm((P - A) - t * e);
  return t >= 0 && t <= L && rho <= r0 + (r1 - r0) * t / L;
}

void check_member(const Member& m, std::uint32_t seed, int modes_seen[4]) {
  std::mt19937 rng(seed);
  const double rb = 0.125;
  const double rmax = std::max(m.r0, m.r1);
  const Vec3 e = (1.0 / norm(m.b - m.a)) * (m.b - m.a);
  const double L = norm(m.b - m.a);
  std::uniform_real_distribution<double> ut(-2 * rb, L + 2 * rb), ur(0, rmax + 2 * rb), ua(0, 2 * M_PI);
  Vec3 u1 = cross(e, Vec3{0.3, 0.5, 0.81});
  u1 = (1.0 / norm(u1)) * u1;
  const Vec3 u2 = cross(e, u1);
  int tested = 0;
  while (tested < 100000) {
    const double t = ut(rng), r = ur(rng), a = ua(rng);
    const Vec3 P = m.a + t * e + (r * std::cos(a)) * u1 + (r * std::sin(a)) * u2;
    if (inside_solid(m.a, m.b, m.r0, m.r1, P)) continue;  // ice centres stay outside steel
    ++tested;
    const Closest ref = brute_closest(m.a, m.b, m.r0, m.r1, P);
    const MemberHit h = member_contact(m, {0, 0, 0}, P, rb);
    if (ref.dist >= rb + 1e-9) {
      ASSERT_EQ(h.mode, kNoContact) << "false contact at distance " << ref.dist;
      continue;
    }
    if (ref.dist <= rb - 1e-9) {
      ASSERT_NE(h.mode, kNoContact) << "missed contact at distance " << ref.dist;
    }
    if (h.mode == kNoContact) continue;
    ++modes_seen[h.mode];
    ASSERT_NEAR(h.overlap, rb - ref.dist, 1e-6);
    ASSERT_LT(norm(h.point - ref.point), 1e-6) << "mode " << h.mode;
    const Vec3 n_ref = (1.0 / ref.dist) * (P - ref.point);
    ASSERT_LT(norm(h.normal - n_ref), 1e-6 / rb) << "mode " << h.mode;
  }
}

}  // namespace

// Paper Fig. 5: side, base and edge contact of a cylinder, against brute force on 100,000
// random spheres around an oblique member (error under 1e-6 m).
TEST(StructureContact, CylinderMatchesBruteForce) {
  const Member m{{1.0, -2.0, -3.0}, {2.5, 0.5, 4.0}, 0.6, 0.6, kMemberCylinder, 0};
  int modes[4] = {0, 0, 0, 0};
  check_member(m, 11, modes);
  EXPECT_GT(modes[kSideContact], 1000);
  EXPECT_GT(modes[kBaseContact], 1000);
  EXPECT_GT(modes[kEdgeContact], 100);
}

// The same for an upward-breaking cone frustum (radius 2.0 at the foot, 0.8 at the top).
TEST(StructureContact, ConeMatchesBruteForce) {
  const Member m{{0.0, 0.0, -2.0}, {0.0, 0.0, 1.5}, 2.0, 0.8, kMemberFrustum, 0};
  int modes[4] = {0, 0, 0, 0};
  check_member(m, 12, modes);
  EXPECT_GT(modes[kSideContact], 1000);
  EXPECT_GT(modes[kBaseContact], 1000);
  EXPECT_GT(modes[kEdgeContact], 100);
}

// The generator makes 3 chords of the full height, 3 horizontal braces at each of the
// bays + 1 levels and 3 diagonals a bay, with the lengths the parameters give, every brace
// ending on a chord's centreline.
TEST(TrussGenerator, MembersMatchParameters) {
  TrussSpec t;
  t.chord_spacing = 10.0;
  t.bay_height = 5.0;
  t.z_bottom = -20.0;
  t.z_top = 10.0;
  t.chord_diameter = 0.8;
  t.brace_diameter = 0.35;
  const auto m = truss_members(t, 50.0, 20.0, 30.0, 2);
  const int bays = 6;
  ASSERT_EQ(m.size(), std::size_t(3 + 3 * (bays + 1) + 3 * bays));
  int chords = 0, horiz = 0, diag = 0;
  std::vector<Vec3> chord_axis;
  for (const auto& mem : m) {
    EXPECT_EQ(mem.leg, 2);
    EXPECT_EQ(mem.kind, kMemberCylinder);
    const double len = norm(mem.b - mem.a);
    if (std::abs(len - 30.0) < 1e-9) {
      ++chords;
      EXPECT_DOUBLE_EQ(mem.r0, 0.4);
      chord_axis.push_back(mem.a);
    } else if (std::abs(len - 10.0) < 1e-9) {
      ++horiz;
      EXPECT_DOUBLE_EQ(mem.r0, 0.175);
      EXPECT_NEAR(mem.a.z, mem.b.z, 1e-12);
    } else if (std::abs(len - std::sqrt(100.0 + 25.0)) < 1e-9) {
      ++diag;
      EXPECT_NEAR(std::abs(mem.b.z - mem.a.z), 5.0, 1e-12);
    } else {
      ADD_FAILURE() << "member of unexpected length " << len;
    }
  }
  EXPECT_EQ(chords, 3);
  EXPECT_EQ(horiz, 3 * (bays + 1));
  EXPECT_EQ(diag, 3 * bays);
  // Chords stand at the corners of an equilateral triangle centred on the leg position.
  for (const auto& c : chord_axis) EXPECT_NEAR(std::hypot(c.x - 50.0, c.y - 20.0), 10.0 / std::sqrt(3.0), 1e-9);
  // Every brace end is a joint on a chord axis.
  for (std::size_t k = 3; k < m.size(); ++k)
    for (const Vec3& p : {m[k].a, m[k].b}) {
      bool on_chord = false;
      for (const auto& c : chord_axis) on_chord |= std::hypot(p.x - c.x, p.y - c.y) < 1e-9;
      EXPECT_TRUE(on_chord);
      EXPECT_GE(p.z, t.z_bottom - 1e-9);
      EXPECT_LE(p.z, t.z_top + 1e-9);
    }
}

TEST(TrussGenerator, RejectsImpossibleParameters) {
  TrussSpec t;
  t.chord_diameter = 20.0;
  EXPECT_THROW(truss_members(t, 0, 0, 0, 0), std::invalid_argument);
  t = TrussSpec{};
  t.z_top = t.z_bottom;
  EXPECT_THROW(truss_members(t, 0, 0, 0, 0), std::invalid_argument);
}
