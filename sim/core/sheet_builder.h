#pragma once
// Level-ice sheet as hexagonally close-packed equal spheres, every touching pair bonded.
#include <array>

#include "sim/core/host_state.h"

namespace icedem {

struct SheetSpec {
  double length = 10.0;           // along x, m
  double width = 10.0;            // along y, m
  double thickness = 0.5;         // m
  double diameter = 0.25;         // m
  physics::Vec3 origin{0, 0, 0};  // corner at the plate's bottom face (min x, min y, min z)
  // Plan rotation of the sheet about its origin corner, from +x, counter-clockwise: the sheet's
  // length then runs along this direction (the scene's drift by default).
  double orientation_deg = 0.0;
  // The lattice moved within its own frame (m, along and across the sheet), within one period
  // of the packing: -D < along <= 0 (upstream, so that the ice never starts closer to the
  // legs), |across| <= sqrt(3) D / 2 (two rows, centred). The sheet keeps its
  // shape and its bonds their lengths; only where the rows meet the legs changes. Ensemble
  // members differ by it (docs/model.md, "Ensembles").
  double offset_along = 0.0, offset_across = 0.0;
};

// The sheet's own plan frame: `along` its length, `across` its width (unit vectors).
struct SheetFrame {
  physics::Vec3 along, across;
  physics::Vec3 to_local(const SheetSpec& spec, physics::Vec3 x) const;  // (along, across, z) from the origin
};
SheetFrame sheet_frame(const SheetSpec& spec);
// The sheet's four plan corners in the scene (its origin, then along, across, both; z of the origin).
std::array<physics::Vec3, 4> sheet_corners(const SheetSpec& spec);

// Marks the sheet's boundary bands after build_sheet (first = first particle of the sheet).
struct SheetBoundaries {
  double drive_band = 0.0;  // m from the upstream edge (the sheet's own min x): driven particles
  double edge_band = 0.0;   // m from the lateral edges (its own min y, max y): far-field springs
};
void mark_boundaries(const SheetSpec& spec, const SheetBoundaries& b, int first, HostState& s);

struct SheetLayout {
  int nx, ny, layers;  // spheres in an unshifted row, rows per layer, layers
};

// Hexagonal close packing (ABAB): in-plane spacing D, row spacing D sqrt(3)/2, layer
// spacing D sqrt(2/3). Layers: as many as fit in the thickness (at least one).
SheetLayout sheet_layout(const SheetSpec& spec);

// Number of particles build_sheet makes (rows shifted by D/2 may hold one sphere fewer).
long long sheet_particle_count(const SheetSpec& spec);

// Appends the sheet to `s`, centred in the plate's thickness, sets each particle's plate
// buoyancy slab (the layers tile [0, h]), and bonds every pair closer than D (1 + 1e-6), at most 12 a particle.
// Returns the index of the first particle added.
int build_sheet(const SheetSpec& spec, HostState& s);

// Bonds every pair of particles from `first` on whose centres are within `reach` (host, a
// dense cell grid); bonds end sorted by (i, j).
void bond_touching(HostState& s, int first, double reach);

}  // namespace icedem
