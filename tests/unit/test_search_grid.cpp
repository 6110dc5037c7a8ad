// Claims: the search grid covers the sheet plus its margin; with the ice's drift over the run it
// also covers the drifted sheet, so that drifted particles keep distinct cells instead of piling
// into the clamped edge cells; and the drift is cut back, by one fraction for all displacements,
// where the swept grid would exceed its cell budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "sim/core/material.h"
#include "sim/core/sheet_builder.h"
#include "sim/physics/cell_grid.h"

using namespace icedem;

namespace {

HostState sheet(double length, double width) {
  SheetSpec spec;
  spec.length = length;
  spec.width = width;
  spec.thickness = 0.5;
  spec.diameter = 0.25;
  HostState s;
  build_sheet(spec, s);
  return s;
}

// Distinct cells holding the particles of `s` moved by `d`.
std::size_t distinct_cells(const physics::GridParams& g, const HostState& s, physics::Vec3 d) {
  std::set<unsigned> cells;
  for (const auto& x : s.x) {
    int cx, cy, cz;
    physics::cell_coords(g, x + d, cx, cy, cz);
    cells.insert(physics::cell_index(g, cx, cy, cz));
  }
  return cells.size();
}

}  // namespace

TEST(SearchGrid, DriftedSheetKeepsItsOwnCells) {
  const HostState s = sheet(10, 6);
  const double cell = 0.275, margin = 2.0;
  const physics::Vec3 drift{30, 0, 0};  // 1 m/s for 30 s along +x
  physics::GridParams fixed{}, swept{};
  EXPECT_DOUBLE_EQ(fit_grid(fixed, s, cell, margin, margin), 1.0);
  const std::vector<physics::Vec3> travel{drift};
  EXPECT_DOUBLE_EQ(fit_grid(swept, s, cell, margin, margin, travel), 1.0);
  EXPECT_EQ(fixed.ny, swept.ny);
  EXPECT_EQ(fixed.nz, swept.nz);
  // The swept grid reaches the drifted sheet's far edge plus the margin.
  EXPECT_GE(swept.origin.x + swept.nx * cell, 10 + 30 + margin);
  EXPECT_LE(swept.origin.x + swept.nx * cell, 10 + 30 + margin + 3 * cell);
  // On the swept grid the drifted sheet spreads over as many cells as the sheet at rest; on the
  // fixed grid it is squeezed into the edge column (one cell in x).
  const std::size_t at_rest = distinct_cells(swept, s, {0, 0, 0});
  EXPECT_EQ(distinct_cells(swept, s, drift), at_rest);
  EXPECT_LT(distinct_cells(fixed, s, drift), at_rest / 10);
}

TEST(SearchGrid, VerticalMarginIsItsOwn) {
  const HostState s = sheet(4, 3);
  double xlo = 1e300, zlo = 1e300, zhi = -1e300;
  for (const auto& x : s.x) xlo = std::min(xlo, x.x), zlo = std::min(zlo, x.z), zhi = std::max(zhi, x.z);
  physics::GridParams g{};
  fit_grid(g, s, 0.275, 5.0, 1.0);
  EXPECT_DOUBLE_EQ(g.origin.z, zlo - 1.0);
  EXPECT_EQ(g.nz, static_cast<int>(std::ceil((zhi - zlo + 2.0) / 0.275)) + 1);
  EXPECT_DOUBLE_EQ(g.origin.x, xlo - 5.0);  // the plan margin stays 5 m
}

TEST(SearchGrid, DriftIsCutBackToTheCellBudget) {
  const HostState s = sheet(10, 6);
  const double cell = 0.275, margin = 2.0;
  physics::GridParams fixed{}, swept{};
  fit_grid(fixed, s, cell, margin, margin);
  const double base = double(fixed.nx) * fixed.ny * fixed.nz;
  // 1 km of drift in x and 1 km in y would need about 100 times the fixed grid's cells.
  const std::vector<physics::Vec3> travel{{1000, 0, 0}, {0, -1000, 0}};
  const double covered = fit_grid(swept, s, cell, margin, margin, travel);
  EXPECT_GT(covered, 0.0);
  EXPECT_LT(covered, 1.0);
  const double cells = double(swept.nx) * swept.ny * swept.nz;
  const double budget = std::max(kSweptGridGrowth * base, kSweptCellsPerParticle * double(s.size()));
  EXPECT_LE(cells, budget);
  EXPECT_GT(cells, 0.9 * budget);  // the bisection uses the budget, not a fraction of it
  // Both displacements are cut by the same fraction: the grid grows in +x and -y alike.
  const double grown_x = swept.nx - fixed.nx, grown_y = swept.ny - fixed.ny;
  EXPECT_NEAR(grown_x, grown_y, 2.0);
  EXPECT_NEAR(grown_x * cell, covered * 1000, 2 * cell);
}
