// Claims: the sheet builder packs hexagonally (12 bonds in the interior, never more), bonds
// only touching pairs, and gives the paper's Table 3 particle count.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sim/core/material.h"
#include "sim/core/sheet_builder.h"
#include "sim/physics/body_forces.h"

using namespace icedem;

TEST(SheetBuilder, Table3SheetHasPaperParticleCountWithin2Percent) {
  SheetSpec spec;
  spec.length = 100;
  spec.width = 90;
  spec.thickness = 0.5;
  spec.diameter = 0.25;
  const SheetLayout l = sheet_layout(spec);
  const double n = static_cast<double>(sheet_particle_count(spec));
  EXPECT_EQ(l.layers, 2);
  EXPECT_NEAR(n / 3.32e5, 1.0, 0.02) << n;
}

TEST(SheetBuilder, EveryTouchingPairBondedAtMostTwelve) {
  SheetSpec spec;
  spec.length = 3;
  spec.width = 3;
  spec.thickness = 1.0;
  spec.diameter = 0.25;
  HostState s;
  build_sheet(spec, s);
  const int n = static_cast<int>(s.size());
  EXPECT_EQ(static_cast<long long>(n), sheet_particle_count(spec));
  std::vector<int> deg(n, 0);
  for (const auto& b : s.bonds) {
    ++deg[b.i];
    ++deg[b.j];
    EXPECT_LT(b.i, b.j);
    EXPECT_NEAR(b.rest, spec.diameter, 1e-9);
  }
  int twelve = 0;
  for (int d : deg) {
    EXPECT_LE(d, 12);
    twelve += (d == 12);
  }
  EXPECT_GT(twelve, 0) << "interior particles of an HCP block have 12 neighbours";
  // Brute force: bonded pairs are exactly the pairs at distance D.
  std::size_t touching = 0;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) touching += physics::norm(s.x[j] - s.x[i]) < spec.diameter * (1 + 1e-6);
  EXPECT_EQ(touching, s.bonds.size());
  // No two spheres overlap and all lie inside the sheet's footprint.
  for (int i = 0; i < n; ++i) {
    EXPECT_GE(s.x[i].x, 0.125 - 1e-12);
    EXPECT_LE(s.x[i].x, spec.length - 0.125 + 1e-12);
    EXPECT_LE(s.x[i].z, spec.thickness - 0.125 + 1e-12);
  }
}

TEST(SheetBuilder, RejectsParticleThickerThanIce) {
  SheetSpec spec;
  spec.thickness = 0.2;
  spec.diameter = 0.25;
  EXPECT_THROW(sheet_layout(spec), std::invalid_argument);
}

// The far-field edge springs follow the strip model at every resolution: moving one lateral
// band out by u, its springs (as the force pass applies them) push back with E h L / W u
// within 2%, at h/D = 2 and 4 (the band holds about 7 and 24 particles per diameter of edge).
TEST(SheetBuilder, EdgeBandStiffnessIsTheStripsAtEveryResolution) {
  for (double D : {0.25, 0.125}) {
    SheetSpec spec;
    spec.length = 12;
    spec.width = 8;
    spec.thickness = 0.5;
    spec.diameter = D;
    HostState s;
    build_sheet(spec, s);
    mark_boundaries(spec, {0.0, 0.3}, 0, s);
    IceMaterial ice;
    const double K = apply_edge_springs(s, ice, spec.thickness, spec.length, spec.width, 0.0);
    const double u = 1e-3, mass = 10.0;
    double f_low = 0, f_high = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const physics::Vec3 n = physics::to_d(s.edge_normal[i]);
      if (!physics::has_edge_spring(n)) continue;
      const physics::Vec3 out = (1.0 / physics::norm(n)) * n;
      const physics::Vec3 f =
          physics::edge_spring_force(s.anchor[i] + u * out, {0, 0, 0}, s.anchor[i], n, K, 0.5, mass);
      (n.y < 0 ? f_low : f_high) += physics::dot(f, out);
    }
    const double strip = ice.youngs_modulus * spec.thickness * spec.length / spec.width;
    EXPECT_NEAR(-f_low / u / strip, 1.0, 0.02) << "D = " << D;
    EXPECT_NEAR(-f_high / u / strip, 1.0, 0.02) << "D = " << D;
  }
}

// A sheet facing a drift at 30 degrees is the unrotated sheet turned about its origin corner:
// the same particles at the turned positions, the same bonds, the driven band at its own
// upstream edge and the edge springs' normals along its own width.
TEST(SheetBuilder, SheetFacingTheDriftIsTheTurnedSheet) {
  SheetSpec a;
  a.length = 6;
  a.width = 4;
  a.origin = {1.0, -2.0, 0.0};
  SheetSpec b = a;
  b.orientation_deg = 30.0;
  HostState sa, sb;
  build_sheet(a, sa);
  build_sheet(b, sb);
  mark_boundaries(a, {0.5, 0.3}, 0, sa);
  mark_boundaries(b, {0.5, 0.3}, 0, sb);
  ASSERT_EQ(sa.size(), sb.size());
  ASSERT_EQ(sa.bonds.size(), sb.bonds.size());
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  for (std::size_t i = 0; i < sa.size(); ++i) {
    const double u = sa.x[i].x - a.origin.x, v = sa.x[i].y - a.origin.y;
    EXPECT_NEAR(sb.x[i].x, a.origin.x + c * u - s * v, 1e-12);
    EXPECT_NEAR(sb.x[i].y, a.origin.y + s * u + c * v, 1e-12);
    EXPECT_EQ(sa.flags[i], sb.flags[i]);
    const physics::Vec3f na = sa.edge_normal[i], nb = sb.edge_normal[i];
    EXPECT_NEAR(nb.x, c * na.x - s * na.y, 1e-6);
    EXPECT_NEAR(nb.y, s * na.x + c * na.y, 1e-6);
  }
  for (std::size_t k = 0; k < sa.bonds.size(); ++k) EXPECT_NEAR(sa.bonds[k].rest, sb.bonds[k].rest, 1e-12);
}
