// Claims: a generated first-year ridge has the asked keel depth, keel flank slope and
// macro-porosity (measured from the particles against the shape the keys describe, within
// 2%), and the asked sail height; its rubble blocks are bonded inside (at most 2% of them cut
// in two by the keel's flank) and touch each other
// and the consolidated layer through contacts only; the consolidated layer is one body with
// the sheet; every particle's buoyancy slab is its share of the plate's mass. With
// block_tilt_deg, the blocks leave the lattice's registry (pairs of two bodies meet at spread
// distances, not the lattice's diameter) and still nothing overlaps and every rubble particle
// lies inside the keel's or the sail's outline; with freeze_bond_strength, the only bonds
// between bodies are freeze bonds of that share across gaps below freeze_gap. The turned keel
// does not depend on the number of threads that built it. Freezing where the rubble settled
// bonds exactly the pairs of two bodies within the gap that no bond joins yet (an overlapping
// pair at the touching distance, a pair across a gap at its distance), keeps the bonds there
// with their states, and leaves the list sorted.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <set>
#include <vector>

#include "sim/core/ridge.h"
#include "sim/core/sheet_builder.h"
#include "tests/support/fixtures.h"

using namespace icedem;

namespace {

struct Built {
  SheetSpec sheet;
  RidgeSpec ridge;
  HostState s;
  RidgeResult r;
  int sheet_n = 0;
  double draft = 0;
};

Built build(double porosity = 0.3, double tilt = 0.0, double freeze = 0.0, bool random_lattice = false) {
  Built b;
  b.sheet.length = 24;
  b.sheet.width = 4;
  b.sheet.thickness = 0.5;
  b.sheet.diameter = 0.25;
  build_sheet(b.sheet, b.s);
  b.sheet_n = static_cast<int>(b.s.size());
  b.draft = 930.0 / 1035.0 * 0.5;
  b.ridge.enabled = true;
  b.ridge.distance = 12;
  b.ridge.consolidated_thickness = 0.75;
  b.ridge.keel_depth = 6.0;
  b.ridge.keel_slope_deg = 40.0;
  b.ridge.keel_bottom_width = 2.0;
  b.ridge.sail_height = 1.0;
  b.ridge.sail_slope_deg = 30.0;
  b.ridge.porosity = porosity;
  b.ridge.block_size = 0.5;
  b.ridge.block_tilt_deg = tilt;
  b.ridge.freeze_bond_strength = freeze;
  b.ridge.random_block_lattice = random_lattice;
  b.r = add_ridge(b.sheet, b.ridge, b.draft, true, b.s);
  return b;
}

}  // namespace

TEST(Ridge, KeelDepthSlopeAndPorosityAsAsked) {
  const Built b = build();
  const double layer = 0.25 * std::sqrt(2.0 / 3.0);
  const double z_ctop = 0.5 - 0.75;  // the consolidated layer's bottom in the sheet's frame
  // Keel particles: below the consolidated layer. Each stands for a cell a layer high.
  std::map<long, double> widest;  // per lattice level: the largest distance from the axis
  double bottom = 1e300;
  long keel = 0;
  for (std::size_t i = b.sheet_n; i < b.s.size(); ++i) {
    const auto& x = b.s.x[i];
    if (x.z >= z_ctop) continue;
    ++keel;
    bottom = std::min(bottom, x.z - 0.5 * layer);
    const long level = std::lround(x.z / layer * 8);
    widest[level] = std::max(widest[level], std::abs(x.x - 12.0));
  }
  ASSERT_GT(keel, 1000);
  const double depth = b.draft - bottom;
  EXPECT_NEAR(depth / 6.0, 1.0, 0.02) << "keel bottom " << depth << " m below the waterline";
  // The flank: least squares of z against the widest |s| of each level (the blocks removed for
  // the porosity leave the outermost cells of most levels in place).
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const auto& [level, w] : widest) {
    const double z = level * layer / 8;
    if (z < b.draft - 6.0 + 0.5 || z > z_ctop - 0.5) continue;  // the flank, away from its ends
    sx += w, sy += z, sxx += w * w, sxy += w * z, ++n;
  }
  ASSERT_GT(n, 10);
  const double slope = std::atan((n * sxy - sx * sy) / (n * sxx - sx * sx)) * 180.0 / M_PI;
  EXPECT_NEAR(slope / 40.0, 1.0, 0.02) << "flank at " << slope << " deg";
  // Porosity against the trapezoid the keys describe (its area x the sheet's width): each
  // particle carries h / L of a column of sqrt(3)/2 D^2.
  const double hk = z_ctop - (b.draft - 6.0);
  const double top = 2.0 + 2.0 * hk / std::tan(40.0 * M_PI / 180.0);
  const double volume = 0.5 * (top + 2.0) * hk * 4.0;
  const double solid = keel * (std::sqrt(3.0) / 2.0 * 0.25 * 0.25) * 0.25;
  EXPECT_NEAR((1.0 - solid / volume) / 0.3, 1.0, 0.02) << "porosity " << 1.0 - solid / volume;
  EXPECT_NEAR(b.r.keel_porosity / 0.3, 1.0, 0.02);
  // The sail: its highest particle's cell reaches the asked height above the sheet.
  double sail_top = -1e300;
  for (std::size_t i = b.sheet_n; i < b.s.size(); ++i)
    if (b.s.x[i].z > 0.5) sail_top = std::max(sail_top, b.s.x[i].z + 0.5 * layer);
  EXPECT_NEAR(sail_top - 0.5, 1.0, 0.5 * layer);
  EXPECT_GT(b.r.sail, 0);
}

TEST(Ridge, BlocksTouchThroughContactsOnly) {
  const Built b = build();
  const double z_ctop = 0.5 - 0.75;
  // Group of each particle: the sheet with the consolidated layer (bonded to it), or a block.
  const auto root = test_support::bonded_pieces(b.s);
  std::set<int> sheet_roots;
  for (int i = 0; i < b.sheet_n; ++i) sheet_roots.insert(root[i]);
  EXPECT_EQ(sheet_roots.size(), 1u) << "the sheet is one body";
  long consolidated = 0, rubble_pieces_in_sheet = 0;
  for (std::size_t i = b.sheet_n; i < b.s.size(); ++i) {
    const double z = b.s.x[i].z;
    const bool in_layer = z >= z_ctop && z < 0.0;
    if (in_layer) {
      ++consolidated;
      EXPECT_TRUE(sheet_roots.count(root[i])) << "consolidated particle " << i << " is not bonded to the sheet";
    } else {
      rubble_pieces_in_sheet += sheet_roots.count(root[i]);
    }
  }
  EXPECT_EQ(consolidated, b.r.consolidated);
  EXPECT_EQ(rubble_pieces_in_sheet, 0) << "rubble bonded to the sheet or the consolidated layer";
  // Rubble pieces: many, each no larger than a few blocks' volume (a Voronoi cell of the
  // 0.5 m cubes holds about 11 lattice sites).
  std::map<int, int> size;
  for (std::size_t i = b.sheet_n; i < b.s.size(); ++i)
    if (!sheet_roots.count(root[i])) ++size[root[i]];
  EXPECT_GT(static_cast<int>(size.size()), b.r.keel_blocks / 2);
  // A block's cell cut by the keel's flank may fall apart on the lattice: at most 2% do.
  EXPECT_LE(static_cast<double>(size.size()), 1.02 * (b.r.keel_blocks + b.r.sail_blocks));
  int largest = 0;
  for (const auto& [r, n] : size) largest = std::max(largest, n);
  EXPECT_LT(largest, 60) << "a rubble piece larger than a few blocks: blocks bonded to each other";
  // Every particle's buoyancy slab is its mass share, h / L = 0.25 m.
  for (std::size_t i = 0; i < b.s.size(); ++i) ASSERT_NEAR(b.s.slab_lo[i] + b.s.slab_hi[i], 0.25, 1e-6) << i;
  // Nothing overlaps: the ridge continues the sheet's lattice.
  for (const auto& bond : b.s.bonds) ASSERT_GT(bond.rest, 0.25 * (1 - 1e-6));
}

TEST(Ridge, ImpossibleRidgesNameTheirKey) {
  SheetSpec sheet;
  sheet.length = 10;
  sheet.width = 3;
  auto message = [&](RidgeSpec r, bool plate = true) {
    if (r.distance == RidgeSpec{}.distance) r.distance = 5.0;
    HostState s;
    build_sheet(sheet, s);
    r.enabled = true;
    try {
      add_ridge(sheet, r, 0.45, plate, s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  RidgeSpec shallow;
  shallow.keel_depth = 0.5;  // hardly below the sheet
  EXPECT_NE(message(shallow).find("ridge.keel_depth"), std::string::npos) << message(shallow);
  RidgeSpec dense;
  dense.porosity = 0.1;  // the sphere model's lattice is 74% ice: 10% voids cannot be had
  EXPECT_NE(message(dense, false).find("ridge.porosity"), std::string::npos) << message(dense, false);
  RidgeSpec outside;
  outside.distance = 12;
  EXPECT_NE(message(outside).find("ridge.distance"), std::string::npos) << message(outside);
}

TEST(Ridge, TurnedBlocksLeaveTheLatticeWithoutOverlapAndFreezeBondsJoinThem) {
  const Built b = build(0.45, 15.0, 0.2);
  ASSERT_GT(b.r.keel, 1000);
  const std::vector<int> body = [&] {
    // Bodies from the intact bonds alone (strength 1): the sheet with its layer, each block.
    HostState intact = b.s;
    intact.bonds.clear();
    intact.bond_state.clear();
    for (std::size_t k = 0; k < b.s.bonds.size(); ++k)
      if (b.s.bonds[k].strength == 1.0f) {
        intact.bonds.push_back(b.s.bonds[k]);
        intact.bond_state.push_back(b.s.bond_state[k]);
      }
    return test_support::bonded_pieces(intact);
  }();
  // Every pair of particles of two bodies: at least a diameter apart; their distances spread
  // (out of registry): fewer than a tenth sit at the lattice's diameter.
  const double D = 0.25;
  long between = 0, at_lattice = 0;
  double closest = 1e300;
  for (std::size_t i = b.sheet_n; i < b.s.size(); ++i)
    for (std::size_t j = 0; j < b.s.size(); ++j) {
      if (j == i || body[i] == body[j]) continue;
      const double r = physics::norm(b.s.x[j] - b.s.x[i]);
      if (r > 1.1 * D) continue;
      closest = std::min(closest, r);
      ++between;
      at_lattice += std::abs(r - D) < 1e-6 * D;
    }
  ASSERT_GT(between, 100);
  EXPECT_GE(closest, D * (1 - 1e-6)) << "bodies overlap";
  EXPECT_LT(static_cast<double>(at_lattice), 0.1 * between)
      << at_lattice << " of " << between << " pairs on the lattice";
  // Inside the outlines: no rubble below the keel's bottom or beyond its flanks.
  const double z_kb = b.draft - 6.0, z_ctop = 0.5 - 0.75, ta = std::tan(40.0 * M_PI / 180.0);
  for (std::size_t i = b.sheet_n; i < b.s.size(); ++i) {
    const auto& x = b.s.x[i];
    if (x.z >= z_ctop) continue;
    ASSERT_GE(x.z, z_kb - 1e-9) << i;
    ASSERT_LE(std::abs(x.x - 12.0), 1.0 + (x.z - z_kb) / ta + 1e-9) << i;
  }
  // Bonds between bodies: freeze bonds only, of the asked share, across gaps below 2 cm.
  int freeze = 0;
  for (const auto& bond : b.s.bonds) {
    if (body[bond.i] == body[bond.j]) {
      EXPECT_EQ(bond.strength, 1.0f);
      continue;
    }
    ++freeze;
    EXPECT_FLOAT_EQ(bond.strength, 0.2f);
    EXPECT_LE(bond.rest, D + 0.02 + 1e-9);
  }
  EXPECT_EQ(freeze, b.r.freeze_bonds);
  EXPECT_GT(freeze, 100);
  EXPECT_NEAR(b.r.keel_porosity / 0.45, 1.0, 0.02);
}

// The blocks' relaxation runs in parallel over the blocks (OpenMP); each block sums its
// pushes in its own particles' order, so one thread and three give the same keel, bit for bit.
TEST(Ridge, TurnedKeelIsTheSameOnAnyNumberOfThreads) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Built one = build(0.4, 10.0);
  omp_set_num_threads(3);
  const Built three = build(0.4, 10.0);
  omp_set_num_threads(threads);
  ASSERT_GT(one.r.keel, 1000);
  ASSERT_GT(one.r.overlap_removed, 0);  // the turns moved blocks into each other: the relaxation had work
  ASSERT_EQ(one.s.size(), three.s.size());
  for (std::size_t i = 0; i < one.s.size(); ++i) {
    ASSERT_EQ(one.s.x[i].x, three.s.x[i].x) << i;
    ASSERT_EQ(one.s.x[i].y, three.s.x[i].y) << i;
    ASSERT_EQ(one.s.x[i].z, three.s.x[i].z) << i;
  }
  EXPECT_EQ(one.r.overlap_removed, three.r.overlap_removed);
}

namespace {

// The bonds inside the blocks (between two rubble particles of one body): the Kolmogorov-Smirnov
// distance of their |n_z| from the uniform distribution on [0, 1] (what directions uniform on
// the sphere give), and the share of them within 0.05 of level.
struct Fabric {
  double ks = 0, level_share = 0;
  long bonds = 0;
};
Fabric rubble_fabric(const Built& b) {
  std::vector<double> nz;
  for (const auto& bond : b.s.bonds) {
    if (bond.i < b.sheet_n || bond.j < b.sheet_n || bond.strength != 1.0f) continue;
    const auto dx = b.s.x[bond.j] - b.s.x[bond.i];
    if (b.s.x[bond.i].z >= 0.5 - 0.75 && b.s.x[bond.i].z < 0.5) continue;  // the consolidated layer
    nz.push_back(std::abs(dx.z) / physics::norm(dx));
  }
  std::sort(nz.begin(), nz.end());
  Fabric f;
  f.bonds = static_cast<long>(nz.size());
  for (std::size_t k = 0; k < nz.size(); ++k) {
    const double n = static_cast<double>(nz.size());
    f.ks = std::max({f.ks, std::abs(nz[k] - k / n), std::abs(nz[k] - (k + 1) / n)});
    f.level_share += (nz[k] < 0.05) / n;
  }
  return f;
}

}  // namespace

// ridge.block_lattice = "random": each block's cell is filled with its own lattice turned
// uniformly at random, so the rubble's fabric is isotropic (the bonds inside the blocks point
// every way: their |n_z| uniform, where the aligned blocks hold half of them level), with no
// two bodies overlapping by more than 0.1% of a diameter, inside the outlines, at the asked porosity (2%), the same
// on any number of threads.
TEST(Ridge, RandomBlockLatticesMakeIsotropicRubbleWithoutOverlap) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Built b = build(0.4, 0.0, 0.0, true);
  omp_set_num_threads(3);
  const Built again = build(0.4, 0.0, 0.0, true);
  omp_set_num_threads(threads);
  const Built aligned = build(0.4);
  ASSERT_GT(b.r.keel, 1000);
  EXPECT_NEAR(b.r.keel_porosity / 0.4, 1.0, 0.02);
  ASSERT_EQ(b.s.size(), again.s.size());
  for (std::size_t i = 0; i < b.s.size(); ++i) ASSERT_EQ(physics::norm(b.s.x[i] - again.s.x[i]), 0.0) << i;
  const Fabric iso = rubble_fabric(b), layered = rubble_fabric(aligned);
  ASSERT_GT(iso.bonds, 3000);
  // The 1% critical distance for the blocks as the sample (each block's bonds share one turn).
  const double critical = 1.63 / std::sqrt(static_cast<double>(b.r.keel_blocks + b.r.sail_blocks));
  EXPECT_LT(iso.ks, critical) << "random lattices: |n_z| not uniform (" << iso.bonds << " bonds)";
  EXPECT_GT(layered.ks, 0.3) << "the aligned blocks' bonds should be far from uniform";
  EXPECT_NEAR(layered.level_share, 0.5, 0.02);
  EXPECT_LT(iso.level_share, 0.1);
  // Nothing overlaps between bodies; every rubble particle inside the keel's or the sail's
  // outline; the blocks' insides bonded (no more pieces than blocks, 2% for cut cells).
  const auto root = test_support::bonded_pieces(b.s);
  const double D = 0.25, z_kb = b.draft - 6.0, z_ctop = 0.5 - 0.75, ta = std::tan(40.0 * M_PI / 180.0);
  double closest = 1e300;
  std::map<int, int> pieces;
  for (std::size_t i = b.sheet_n; i < b.s.size(); ++i) {
    const auto& x = b.s.x[i];
    if (x.z < z_ctop) {
      ASSERT_GE(x.z, z_kb - 1e-9) << i;
      ASSERT_LE(std::abs(x.x - 12.0), 1.0 + (x.z - z_kb) / ta + 1e-9) << i;
      ++pieces[root[i]];
    }
    for (std::size_t j = 0; j < b.s.size(); ++j)
      if (j != i && root[i] != root[j]) closest = std::min(closest, physics::norm(b.s.x[j] - b.s.x[i]));
  }
  EXPECT_GE(closest, D * (1 - 1e-3 - 1e-9)) << "bodies overlap by more than the relaxation's 0.1% of D";
  EXPECT_LE(static_cast<double>(pieces.size()), 1.02 * b.r.keel_blocks);
  EXPECT_GT(static_cast<double>(pieces.size()), 0.5 * b.r.keel_blocks);
  std::printf(
      "random block lattices: %d keel particles, %d keel blocks, %d particles left out for overlap, KS %.3f (critical "
      "%.3f), "
      "level share %.3f (aligned %.3f, KS %.3f)\n",
      b.r.keel, b.r.keel_blocks, b.r.overlap_removed, iso.ks, critical, iso.level_share, layered.level_share,
      layered.ks);
}

TEST(Ridge, SettledFreezeJoinsTouchingBodiesOnceAndKeepsTheBondsThere) {
  const double D = 0.25, gap = 0.02;
  HostState s;
  // Body 0: particles 0 and 1, bonded. Body 1: particle 2 overlapping particle 1 by 1 cm, and
  // particle 3 bonded to it. Body 2: particle 4, 1 cm beyond touching particle 3. Body 3:
  // particle 5, 3 cm beyond touching particle 4 (wider than the gap).
  for (double x : {0.0, D, 2 * D - 0.01, 3 * D - 0.01, 4 * D, 5 * D + 0.03}) s.add_particle({x, 0, 0});
  s.add_bond(0, 1, D);
  s.add_bond(2, 3, D);
  s.finalize_bonds();
  s.bond_state[1].r_max = 0.5f;  // bond 2-3 has been loaded: the freeze must not reset it
  const std::vector<long long> body{0, 0, 1, 1, 2, 3};
  EXPECT_EQ(freeze_settled_bonds(s, body, D, 0.0, gap), 0) << "no share, no freeze bonds";
  ASSERT_EQ(freeze_settled_bonds(s, body, D, 0.2, gap), 2);
  ASSERT_EQ(s.bonds.size(), 4u);
  ASSERT_EQ(s.bond_state.size(), 4u);
  for (std::size_t k = 1; k < s.bonds.size(); ++k)
    EXPECT_TRUE(s.bonds[k - 1].i < s.bonds[k].i ||
                (s.bonds[k - 1].i == s.bonds[k].i && s.bonds[k - 1].j < s.bonds[k].j));
  std::map<std::pair<int, int>, std::size_t> at;
  for (std::size_t k = 0; k < s.bonds.size(); ++k) at[{s.bonds[k].i, s.bonds[k].j}] = k;
  ASSERT_TRUE(at.count({1, 2}) && at.count({3, 4}));
  EXPECT_FALSE(at.count({4, 5})) << "3 cm apart: beyond the freeze gap";
  const std::size_t k01 = at[{0, 1}], k12 = at[{1, 2}], k23 = at[{2, 3}], k34 = at[{3, 4}];
  const BondPair &over = s.bonds[k12], &across = s.bonds[k34];
  EXPECT_DOUBLE_EQ(over.rest, D) << "an overlapping pair freezes at the touching distance";
  EXPECT_NEAR(across.rest, D + 0.01, 1e-12) << "a pair across a gap freezes at its distance";
  EXPECT_FLOAT_EQ(over.strength, 0.2f);
  EXPECT_FLOAT_EQ(s.bonds[k01].strength, 1.0f);
  EXPECT_FLOAT_EQ(s.bond_state[k23].r_max, 0.5f);
  EXPECT_EQ(s.bond_state[k12].status, physics::kBondIntact);
  EXPECT_EQ(freeze_settled_bonds(s, body, D, 0.2, gap), 0) << "a second freeze finds every pair bonded";
}
