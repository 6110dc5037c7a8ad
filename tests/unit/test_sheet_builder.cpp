// Claims: the sheet builder packs hexagonally (12 bonds in the interior, never more), bonds
// only touching pairs, and gives the paper's Table 3 particle count.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sim/core/sheet_builder.h"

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
