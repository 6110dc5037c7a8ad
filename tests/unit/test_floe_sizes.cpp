// Claims: floes are the connected pieces left apart from the parent sheet (the one holding
// driven, fixed or edge-spring particles); each floe's extent is measured along and across the
// drift (centres' span plus one diameter); pieces below the size cut are counted as rubble, and
// the summary's means, median and mass-weighted mean follow from the floes alone.
#include <gtest/gtest.h>

#include <vector>

#include "sim/io/floe_sizes.h"

using namespace icedem;

namespace {

// A row of `n` particles along x from (x0, y), spacing D, all with label `l`.
void row(HostState& s, std::vector<int>& label, int n, double x0, double y, double D, int l) {
  for (int k = 0; k < n; ++k) {
    s.add_particle({x0 + k * D, y, 0});
    label.push_back(l);
  }
}

}  // namespace

TEST(FloeSizes, ParentLeftOutExtentsAlongAndAcrossTheDrift) {
  const double D = 0.25;
  HostState s;
  std::vector<int> label;
  row(s, label, 8, 0.0, 0.0, D, 0);   // parent: its first particle is driven
  row(s, label, 4, 5.0, 0.0, D, 8);   // floe A: 4 along x, 1 across
  row(s, label, 4, 5.0, D, D, 8);     // floe A, second row: 4 x 2
  row(s, label, 1, 9.0, 0.0, D, 16);  // a single particle: rubble under a cut of 2
  s.flags[0] = kParticleDriven;
  long long parent = 0;
  const auto floes = io::measure_floes(label, s, 10.0, D, 1, {1, 0, 0}, &parent);
  EXPECT_EQ(parent, 8);
  ASSERT_EQ(floes.size(), 2u);
  EXPECT_EQ(floes[0].particles, 8);  // largest first
  EXPECT_NEAR(floes[0].along_m, 4 * D, 1e-12);
  EXPECT_NEAR(floes[0].across_m, 2 * D, 1e-12);
  EXPECT_NEAR(floes[0].mass_kg, 80.0, 1e-12);
  EXPECT_NEAR(floes[0].x, 5.0 + 1.5 * D, 1e-12);
  // The same ice drifting along +y: along and across swap.
  const auto turned = io::measure_floes(label, s, 10.0, D, 1, {0, 2, 0}, nullptr);
  EXPECT_NEAR(turned[0].along_m, 2 * D, 1e-12);
  EXPECT_NEAR(turned[0].across_m, 4 * D, 1e-12);

  const io::FloeSummary sum = io::summarise_floes(floes, 2, parent);
  EXPECT_EQ(sum.floes, 1);
  EXPECT_EQ(sum.rubble_pieces, 1);
  EXPECT_EQ(sum.rubble_particles, 1);
  EXPECT_NEAR(sum.along_mean, 4 * D, 1e-12);
}

TEST(FloeSizes, EdgeSpringPiecesBelongToTheParent) {
  const double D = 0.1;
  HostState s;
  std::vector<int> label;
  row(s, label, 3, 0.0, 0.0, D, 0);
  row(s, label, 3, 1.0, 0.0, D, 3);
  s.edge_normal[4] = {0.f, 1.f, 0.f};  // held by a far-field spring
  long long parent = 0;
  const auto floes = io::measure_floes(label, s, 1.0, D, 2, {1, 0, 0}, &parent);
  EXPECT_EQ(parent, 3);
  ASSERT_EQ(floes.size(), 1u);
  EXPECT_EQ(floes[0].label, 0);
  EXPECT_NEAR(floes[0].area_m2, 3 * 0.8660254037844386 * D * D / 2, 1e-12);  // two layers
}

TEST(FloeSizes, RubbleCutIsAPieceOfPlanAreaBelowThicknessSquared) {
  // 0.5 m ice of D = 0.25 m in two layers: 0.0271 m^2 a particle, h^2 = 0.25 m^2 -> 10 particles.
  EXPECT_NEAR(io::plan_area_per_particle(0.25, 2), 0.8660254037844386 * 0.0625 / 2, 1e-15);
  EXPECT_EQ(io::floe_min_particles(0.25, 0.5, 2), 10);
  EXPECT_EQ(io::floe_min_particles(1.0, 0.1, 1), 2);  // never a single particle
}

TEST(FloeSizes, SummaryMedianAndMassWeightedMean) {
  std::vector<io::FloeSize> f(3);
  f[0].particles = 30, f[0].mass_kg = 30, f[0].along_m = 3.0;
  f[1].particles = 10, f[1].mass_kg = 10, f[1].along_m = 1.0;
  f[2].particles = 20, f[2].mass_kg = 20, f[2].along_m = 1.5;
  const io::FloeSummary s = io::summarise_floes(f, 10, 0);
  EXPECT_EQ(s.floes, 3);
  EXPECT_NEAR(s.along_mean, 5.5 / 3, 1e-12);
  EXPECT_NEAR(s.along_median, 1.5, 1e-12);
  EXPECT_NEAR(s.along_mass_weighted, (90.0 + 10.0 + 30.0) / 60.0, 1e-12);
  EXPECT_NEAR(s.largest_mass_kg, 30.0, 1e-12);
}
