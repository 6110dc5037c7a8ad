#pragma once
// Cell index of a position in the uniform search grid (paper Fig. 6).
#include "sim/physics/params.h"

namespace icedem::physics {

ICEDEM_HD ICEDEM_INLINE int clamp_cell(double u, int n) {
  // NaN compares false everywhere and lands in cell 0; the status check stops such runs.
  int c = (u > 0.0) ? static_cast<int>(u) : 0;
  return c < n ? c : n - 1;
}

ICEDEM_HD ICEDEM_INLINE void cell_coords(const GridParams& g, Vec3 x, int& cx, int& cy, int& cz) {
  cx = clamp_cell((x.x - g.origin.x) / g.cell, g.nx);
  cy = clamp_cell((x.y - g.origin.y) / g.cell, g.ny);
  cz = clamp_cell((x.z - g.origin.z) / g.cell, g.nz);
}

ICEDEM_HD ICEDEM_INLINE unsigned cell_index(const GridParams& g, int cx, int cy, int cz) {
  return static_cast<unsigned>((cz * g.ny + cy) * g.nx + cx);
}

}  // namespace icedem::physics
