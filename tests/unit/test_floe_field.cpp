// Claims: a sheet cut into floes ([sheet.floes]) has the asked concentration and mean floe
// area (counted from the bonded pieces, not from the generator's own tally), no bond across
// two floes, every floe one bonded piece, floe thicknesses in whole layers with the plate's
// buoyancy column per particle kept, level ice outside the region untouched, and the same
// floes for the same seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <stdexcept>
#include <vector>

#include "sim/core/floe_field.h"
#include "sim/core/sheet_builder.h"
#include "tests/support/fixtures.h"

using namespace icedem;

namespace {

SheetSpec big_sheet() {
  SheetSpec spec;
  spec.length = 60;
  spec.width = 40;
  spec.thickness = 0.5;
  spec.diameter = 0.25;
  return spec;
}

// Particles of the bottom layer (the sheet's lowest centres).
std::vector<char> bottom_layer(const HostState& s) {
  double zmin = 1e300;
  for (const auto& x : s.x) zmin = std::min(zmin, x.z);
  std::vector<char> b(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) b[i] = s.x[i].z < zmin + 0.01;
  return b;
}

}  // namespace

TEST(FloeField, ConcentrationAndMeanFloeAreaAsAsked) {
  for (const double c : {0.6, 0.7, 0.9}) {
    const SheetSpec spec = big_sheet();
    HostState level, s;
    build_sheet(spec, level);
    build_sheet(spec, s);
    FloeFieldSpec f;
    f.enabled = true;
    f.mean_diameter = 5.0;
    f.concentration = c;
    const FloeFieldResult r = break_into_floes(spec, f, 0, s);
    // Concentration: the plan's cover, bottom-layer particles after over before.
    const auto b0 = bottom_layer(level), b1 = bottom_layer(s);
    const double cover = double(std::count(b1.begin(), b1.end(), 1)) / double(std::count(b0.begin(), b0.end(), 1));
    EXPECT_NEAR(cover / c, 1.0, 0.02) << "concentration " << c;
    EXPECT_NEAR(r.concentration, cover, 1e-12);
    // Mean floe area from the bonded pieces whose particles all lie 5 m inside the sheet.
    const auto root = test_support::bonded_pieces(s);
    std::map<int, double> area;
    std::set<int> at_edge;
    const double column = std::sqrt(3.0) / 2.0 * spec.diameter * spec.diameter;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (b1[i]) area[root[i]] += column;
      const auto& x = s.x[i];
      if (x.x < 5 || x.x > spec.length - 5 || x.y < 5 || x.y > spec.width - 5) at_edge.insert(root[i]);
    }
    double sum = 0;
    int n = 0;
    for (const auto& [k, a] : area)
      if (!at_edge.count(k)) sum += a, ++n;
    ASSERT_GT(n, 20);
    const double asked = M_PI * 25.0 / 4.0;
    EXPECT_NEAR(sum / n / asked, 1.0, 0.05) << "concentration " << c << ": " << n << " floes";
    EXPECT_NEAR(r.mean_area / asked, 1.0, 0.05);
  }
}

TEST(FloeField, NoBondAcrossFloesAndEachFloeOnePiece) {
  const SheetSpec spec = big_sheet();
  HostState s;
  build_sheet(spec, s);
  const std::size_t bonds_before = s.bonds.size();
  FloeFieldSpec f;
  f.enabled = true;
  f.mean_diameter = 4.0;
  f.concentration = 1.0;  // touching floes: only the bonds tell them apart
  const FloeFieldResult r = break_into_floes(spec, f, 0, s);
  EXPECT_EQ(s.size(), static_cast<std::size_t>(sheet_particle_count(spec)));
  EXPECT_LT(s.bonds.size(), bonds_before);
  for (const auto& b : s.bonds) ASSERT_EQ(r.floe_of[b.i], r.floe_of[b.j]) << "bond " << b.i << "-" << b.j;
  // Each floe is one bonded piece, and the pieces are the floes.
  const auto root = test_support::bonded_pieces(s);
  std::map<int, std::set<int>> roots_of_floe;
  std::set<int> all_roots;
  for (std::size_t i = 0; i < s.size(); ++i) {
    roots_of_floe[r.floe_of[i]].insert(root[i]);
    all_roots.insert(root[i]);
  }
  for (const auto& [floe, roots] : roots_of_floe) EXPECT_EQ(roots.size(), 1u) << "floe " << floe;
  EXPECT_EQ(static_cast<int>(all_roots.size()), r.floes);
}

TEST(FloeField, ThicknessInWholeLayersKeepsTheBuoyancyColumn) {
  const SheetSpec spec = big_sheet();  // two layers: 0.25 m of the plate's mass each
  HostState s;
  build_sheet(spec, s);
  FloeFieldSpec f;
  f.enabled = true;
  f.mean_diameter = 5.0;
  f.concentration = 0.8;
  f.thickness_min = 0.25;
  f.thickness_max = 0.5;
  const FloeFieldResult r = break_into_floes(spec, f, 0, s);
  EXPECT_EQ(r.layers_min, 1);
  EXPECT_EQ(r.layers_max, 2);
  // Uniform in [0.25, 0.5] rounded to 0.25 or 0.5: both about half the floes, mean near 0.375 m.
  EXPECT_NEAR(r.thickness_mean, 0.375, 0.04);
  // Every particle's buoyancy slab is its layer's share of the column (H / L = 0.25 m), and the
  // thinner floes' particles float 0.25 m higher relative to the sheet.
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_NEAR(s.slab_lo[i] + s.slab_hi[i], 0.25, 1e-6) << "particle " << i;
    EXPECT_TRUE(r.thinner_by[i] == 0.f || std::abs(r.thinner_by[i] - 0.25f) < 1e-6f);
  }
}

TEST(FloeField, LevelIceOutsideTheChannelKeepsItsBonds) {
  const SheetSpec spec = big_sheet();
  HostState level, s;
  build_sheet(spec, level);
  build_sheet(spec, s);
  FloeFieldSpec f;
  f.enabled = true;
  f.mean_diameter = 3.0;
  f.concentration = 0.7;
  f.from = 30.0;
  f.channel_width = 16.0;
  const FloeFieldResult r = break_into_floes(spec, f, 0, s);
  auto level_bonds = [&](const HostState& h, auto outside) {
    std::size_t n = 0;
    for (const auto& b : h.bonds) n += outside(h.x[b.i]) && outside(h.x[b.j]);
    return n;
  };
  // Well clear of the channel (1 m margin): the same bonds as the level sheet.
  auto clear = [&](const physics::Vec3& x) { return x.x < 29.0 || std::abs(x.y - 20.0) > 9.0; };
  EXPECT_EQ(level_bonds(s, clear), level_bonds(level, clear));
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (clear(s.x[i])) {
      ASSERT_EQ(r.floe_of[i], -1);
    }
  }
  // Inside the channel the ice is broken: no bond reaches from the level ice into a floe.
  for (const auto& b : s.bonds) ASSERT_EQ(r.floe_of[b.i] < 0, r.floe_of[b.j] < 0);
  EXPECT_GT(r.floes, 10);
}

TEST(FloeField, SameSeedSameFloesOtherSeedOthers) {
  const SheetSpec spec = big_sheet();
  auto cut = [&](std::uint64_t seed) {
    HostState s;
    build_sheet(spec, s);
    FloeFieldSpec f;
    f.enabled = true;
    f.concentration = 0.7;
    f.seed = seed;
    break_into_floes(spec, f, 0, s);
    return s;
  };
  const HostState a = cut(1), b = cut(1), c = cut(2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.x[i].x, b.x[i].x);
  EXPECT_EQ(a.bonds.size(), b.bonds.size());
  EXPECT_TRUE(a.size() != c.size() || a.bonds.size() != c.bonds.size());
}

TEST(FloeField, ImpossibleSpecsNameTheirKey) {
  const SheetSpec spec = big_sheet();
  auto message = [&](FloeFieldSpec f) {
    HostState s;
    build_sheet(spec, s);
    f.enabled = true;
    try {
      break_into_floes(spec, f, 0, s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  FloeFieldSpec tiny;
  tiny.mean_diameter = 0.5;  // two particles across
  EXPECT_NE(message(tiny).find("sheet.floes.mean_diameter"), std::string::npos) << message(tiny);
  FloeFieldSpec outside;
  outside.from = 59.9;
  EXPECT_NE(message(outside).find("sheet.floes.from"), std::string::npos) << message(outside);
  FloeFieldSpec thin;
  thin.thickness_min = 0.1;  // below half a layer's share
  thin.thickness_max = 0.5;
  EXPECT_NE(message(thin).find("sheet.floes.thickness_min"), std::string::npos) << message(thin);
}
