#pragma once
// A first-year ridge in the level sheet (docs/model.md, "First-year ridges"): a consolidated
// layer thicker than the sheet, a keel of rubble blocks below it and a sail above, straight
// along an axis across the sheet. The ridge's particles continue the sheet's hexagonal
// lattice (its layers downwards and upwards), so that nothing overlaps. The rubble is cut into
// blocks by a 3-D Voronoi tessellation (seeds on a jittered cubic lattice of the block size);
// each block is bonded inside (intact ice) and turned about its centre by a random small
// rotation, so that blocks do not sit in each other's lattice hollows (a particle that would
// overlap another body is left out); blocks touch each other and the consolidated layer
// through frictional contacts, and, where asked, through freeze bonds of their own strength
// across gaps narrower than `freeze_gap`; whole blocks are removed at random until the keel
// holds the asked macro-porosity.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sim/core/host_state.h"
#include "sim/core/sheet_builder.h"

namespace icedem {

struct RidgeSpec {
  bool enabled = false;
  double distance = 10.0;               // m from the sheet's upstream edge to the ridge's axis, along the sheet
  double angle_deg = 0.0;               // the axis turned from the sheet's across direction (0: square to the drift)
  double consolidated_thickness = 0.0;  // m, the consolidated layer (0: the sheet's thickness)
  double keel_depth = 4.0;              // m below the waterline to the keel's bottom
  double keel_slope_deg = 30.0;         // the keel's flanks from the horizontal
  double keel_bottom_width = 2.0;       // m, the keel's flat bottom
  double sail_height = 0.0;             // m above the sheet's top face (0: no sail)
  double sail_slope_deg = 25.0;
  double porosity = 0.3;        // macro-porosity of the keel and the sail (voids between blocks)
  double block_size = 0.0;      // m, rubble block edge (0: the sheet's thickness)
  double block_tilt_deg = 0.0;  // each block turned by up to this angle about a random axis (0: in registry)
  // The blocks' lattices: false, each block cut from the sheet's lattice (its layers level,
  // the rubble's fabric layered) and turned by up to block_tilt_deg; true, each block's cell
  // filled with its own lattice turned uniformly at random (isotropic rubble,
  // fill_blocks_randomly).
  bool random_block_lattice = false;
  double freeze_bond_strength = 0.0;  // freeze bonds' strengths over the ice's, (0, 1]; 0: no freeze bonds
  double freeze_gap = 0.02;           // m: surfaces closer than this freeze together
  // When the freeze bonds form: false, as the generator places the blocks; true, where the
  // rubble has settled (a run at freeze_time, the calibration box after its consolidation).
  bool freeze_settled = false;
  double freeze_time = 2.0;  // s of simulated time (freeze_settled)
  std::uint64_t seed = 1;
};

struct RidgeResult {
  int consolidated = 0;                  // particles added to the consolidated layer below the sheet
  int keel = 0, sail = 0;                // rubble particles kept
  int keel_blocks = 0, sail_blocks = 0;  // blocks kept
  int freeze_bonds = 0;                  // bonds between blocks, and between blocks and the layer
  // Each particle's body: -1 the sheet and the consolidated layer, 0, 1, ... the blocks (for
  // freeze_settled_bonds).
  std::vector<long long> body;
  int settled_freeze_bonds = 0;  // of freeze_bonds, those made where the keel settled (scene::settle_and_freeze_keel)
  int overlap_removed = 0;       // rubble particles left out where a turned block met another body
  double keel_porosity = 0;      // realised: 1 - ice volume / keel volume
  double keel_volume_per_m = 0;  // m^3 per m of ridge (the cross-section's area)
  double keel_top_width = 0;     // m, at the consolidated layer's bottom
  double keel_depth = 0;         // m below the waterline, as asked
  double consolidated_draft_bottom = 0;  // m below the waterline
};

// Solid ice fraction of the intact lattice in the buoyancy model: the plate model's particle
// carries h / L of a column of plan area sqrt(3)/2 D^2 in a layer spacing of D sqrt(2/3); the
// sphere model's is the packing fraction pi / (3 sqrt 2).
double lattice_solid_fraction(const SheetSpec& sheet, bool plate_model);

// The rubble block of a point (the Voronoi cell of the jittered cubic seed lattice of edge
// `block_size`, docs/model.md "First-year ridges"), as a 64-bit id.
std::uint64_t rubble_block(double x, double y, double z, double block_size, std::uint64_t seed);

// The blocks removed so that the sites (one block id each) keep `keep_share` of their count:
// whole blocks in a random order (from `seed`), stopping at the count nearest the share.
std::vector<std::uint64_t> blocks_to_remove(const std::vector<std::uint64_t>& site_blocks, double keep_share,
                                            std::uint64_t seed);

// A block's rotation (row-major 3x3) about its centre: an axis uniform on the sphere and an
// angle uniform in +-tilt_deg, both from a hash of the block id and the seed.
std::array<double, 9> block_rotation(std::uint64_t block, double tilt_deg, std::uint64_t seed);

// The rubble pipeline, shared by the ridge and the virtual shear box (sim/calibration): lattice
// sites, each of a rubble block (`block`, a rubble_block id) or, with part 0, of the body the
// blocks meet (the consolidated layer, a fixture).
struct RubbleSite {
  physics::Vec3 x;
  int part;  // 0: the body; > 0: rubble of that part (inside() decides by part)
  std::uint64_t block;
};

// Turns every block by block_rotation about its centre, moves the blocks as rigid bodies until
// they hardly overlap, leaves out what then lies outside its part's outline (`inside`), and
// leaves out every rubble site still closer than a diameter to another body or to a `fixed`
// point (nothing overlaps). tilt_deg 0: the sites stay on the lattice (in registry). Returns
// the number of sites left out for overlap.
int loosen_blocks(std::vector<RubbleSite>& sites, const std::vector<physics::Vec3>& fixed, double d, double tilt_deg,
                  std::uint64_t seed, const std::function<bool(int, const physics::Vec3&)>& inside);

// Isotropic rubble: replaces the rubble sites (part > 0) of every block by a fill of the
// block's Voronoi cell with the sheet's hexagonal lattice (spacing d) turned about the block's
// seed by a rotation uniform over all orientations, at a random phase (both from a hash of the
// block id and `seed`); a fill site is kept where `inside` holds for one of the parts the
// block's sites had. Then, as loosen_blocks does with turned blocks, moves the blocks apart
// until they hardly overlap, leaves out what lies outside its outline and every rubble site
// that still overlaps another body by more than the relaxation's tolerance (0.1% of d: the
// relaxation converges to it, and the strict rule of loosen_blocks would then leave out 8%
// more of the rubble for overlaps too small to push). Blocks keep their order of first
// appearance, so the result does not depend on the threads. Returns the sites left out for
// overlap.
int fill_blocks_randomly(std::vector<RubbleSite>& sites, const std::vector<physics::Vec3>& fixed, double d,
                         double block_size, std::uint64_t seed,
                         const std::function<bool(int, const physics::Vec3&)>& inside);

// A rotation (row-major 3x3) uniform over all orientations (Shoemake's unit quaternion from
// three uniforms), from a hash of the block id and the seed.
std::array<double, 9> random_rotation(std::uint64_t block, std::uint64_t seed);

// Removes whole blocks (blocks_to_remove) so that the rubble keeps keep_share of `reference`
// lattice sites; throws std::invalid_argument (key ridge.porosity) when it holds fewer already
// (its remedy named for turned blocks or, with random_lattice, for random lattices).
void keep_rubble_share(std::vector<RubbleSite>& sites, double reference, double keep_share, double solid_fraction,
                       std::uint64_t seed, bool random_lattice = false);

// Rebuilds the bonds of `s`: every touching pair of one body (`group` per particle) as intact
// ice; with freeze_strength > 0, every pair of two bodies whose surfaces lie within freeze_gap
// as a freeze bond of that strength share (its rest length the pair's distance). Returns the
// freeze bonds made.
int bond_bodies(HostState& s, const std::vector<long long>& group, double d, double freeze_strength, double freeze_gap);

// The rubble freezes where it has settled (ridge.freeze = "settled"): every pair of two bodies
// whose surfaces now lie within freeze_gap, and that no bond joins yet, becomes a freeze bond
// of strength share `strength`, its rest length the pair's present distance, or d where the
// two overlap (so that the bond, whose normal spring is the contact's, takes over the
// contact's push unchanged); the bonds already there keep their states. s.bonds stays sorted.
// Returns the bonds made.
int freeze_settled_bonds(HostState& s, const std::vector<long long>& group, double d, double strength,
                         double freeze_gap);

// Adds the ridge to the sheet that build_sheet made in `s` (from particle 0, before the water
// shift, its bottom face at z = 0), with `draft` the sheet's floating draft; rebuilds the bonds
// (the sheet and the consolidated layer one body, each block its own; freeze bonds between
// bodies of strength share freeze_bond_strength). Throws std::invalid_argument naming the key
// for an impossible ridge.
RidgeResult add_ridge(const SheetSpec& sheet, const RidgeSpec& r, double draft, bool plate_model, HostState& s);

}  // namespace icedem
