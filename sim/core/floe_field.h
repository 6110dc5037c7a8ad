#pragma once
// Broken ice: a region of the level sheet cut into floes (docs/model.md, "Broken ice fields").
// The floes are the cells of a Voronoi tessellation of the plan whose seeds sit on a
// hexagonal lattice, each moved at random within a disc (the irregularity). The lattice
// spacing gives each seed the plan area A_f / c, so that after the floes are shrunk to the
// concentration c the mean floe holds A_f = pi d^2 / 4 (d the mean floe diameter). Every
// floe is shrunk by the same gap from its cell's edges (open water between floes); each
// keeps the bonds inside it and none across; its thickness is drawn per floe and realised in
// whole lattice layers.
#include <cstdint>
#include <limits>
#include <vector>

#include "sim/core/host_state.h"
#include "sim/core/sheet_builder.h"

namespace icedem {

struct FloeFieldSpec {
  bool enabled = false;
  double mean_diameter = 5.0;  // m: the mean floe's area is pi d^2 / 4
  double concentration = 0.8;  // area share of ice in the broken region, (0, 1]
  double irregularity = 0.4;   // seed moved up to this share of the lattice spacing, [0, 0.5]
  // Thickness of each floe, drawn uniformly in [min, max] and rounded to whole layers of the
  // lattice (a layer is D sqrt(2/3)); 0: the sheet's thickness.
  double thickness_min = 0.0, thickness_max = 0.0;
  // The broken region in the sheet's own frame (m from its upstream edge, along the length;
  // across: a channel of this width centred on the sheet, infinite: the whole width).
  double from = 0.0;
  double to = std::numeric_limits<double>::infinity();
  double channel_width = std::numeric_limits<double>::infinity();
  std::uint64_t seed = 1;
};

struct FloeFieldResult {
  int floes = 0;                // floes holding at least one particle
  double concentration = 0.0;   // realised: bottom-layer particles kept / those of the region before
  double mean_area = 0.0;       // m^2, plan area of the floes whose cells lie inside the region (0: none)
  double gap = 0.0;             // m, the shrink from each cell edge (negative: none needed)
  double thickness_mean = 0.0;  // m, of the floes (each floe weighted once)
  int layers_min = 0, layers_max = 0;
  // Per particle of the state after the cut: its floe (-1: the level ice outside the region).
  std::vector<int> floe_of;
  // Per particle: how far its floe sits thinner than the sheet (m), for the floating draft.
  std::vector<float> thinner_by;
};

// Seed spacing of the hexagonal lattice: one seed per cell of plan area A_f / c.
double floe_seed_spacing(const FloeFieldSpec& f);

// Cuts the sheet that build_sheet appended to `s` from `first` on (bonded, before the water
// shift) into floes: removes the particles in the gaps and above each floe's thickness and the
// bonds across floes, and renumbers what is left. Throws std::invalid_argument naming the key
// for an impossible spec (no region inside the sheet, floes smaller than a particle).
FloeFieldResult break_into_floes(const SheetSpec& sheet, const FloeFieldSpec& f, int first, HostState& s);

}  // namespace icedem
