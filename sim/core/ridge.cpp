#include "sim/core/ridge.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <unordered_map>
#include <vector>

namespace icedem {

namespace {

std::string key(const char* k) { return std::string("key 'ridge.") + k + "': "; }

std::uint64_t mix(std::uint64_t z) {  // splitmix64's finaliser
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }  // [0, 1)

// Rubble blocks: the cells of a 3-D Voronoi tessellation whose seeds sit one in each cube of
// the block size, moved at random by up to 0.4 of it along each axis (a hash of the cube and
// the seed: no table). The nearest seed lies within two cubes.
struct BlockSeeds {
  double b;
  std::uint64_t seed;
  std::uint64_t cube_key(long long i, long long j, long long k) const {
    return mix(seed * 0x9E3779B97F4A7C15ull ^
               mix(static_cast<std::uint64_t>(i) * 0x632BE59BD9B4E019ull ^
                   static_cast<std::uint64_t>(j) * 0x85157AF5ull ^ static_cast<std::uint64_t>(k) * 0x1F1F1F1Full));
  }
  void seed_of(long long i, long long j, long long k, double& x, double& y, double& z) const {
    const std::uint64_t h = cube_key(i, j, k);
    x = (i + 0.5 + 0.8 * (unit(mix(h + 1)) - 0.5)) * b;
    y = (j + 0.5 + 0.8 * (unit(mix(h + 2)) - 0.5)) * b;
    z = (k + 0.5 + 0.8 * (unit(mix(h + 3)) - 0.5)) * b;
  }
  std::uint64_t nearest(double x, double y, double z) const {
    const long long ci = static_cast<long long>(std::floor(x / b)), cj = static_cast<long long>(std::floor(y / b)),
                    ck = static_cast<long long>(std::floor(z / b));
    double best = 1e300;
    std::uint64_t id = 0;
    for (long long i = ci - 2; i <= ci + 2; ++i)
      for (long long j = cj - 2; j <= cj + 2; ++j)
        for (long long k = ck - 2; k <= ck + 2; ++k) {
          double sx, sy, sz;
          seed_of(i, j, k, sx, sy, sz);
          const double d2 = (x - sx) * (x - sx) + (y - sy) * (y - sy) + (z - sz) * (z - sz);
          if (d2 < best) best = d2, id = cube_key(i, j, k);
        }
    return id;
  }
};

}  // namespace

std::uint64_t rubble_block(double x, double y, double z, double block_size, std::uint64_t seed) {
  return BlockSeeds{block_size, seed}.nearest(x, y, z);
}

std::vector<std::uint64_t> blocks_to_remove(const std::vector<std::uint64_t>& site_blocks, double keep_share,
                                            std::uint64_t seed) {
  std::unordered_map<std::uint64_t, long long> block_sites;
  for (std::uint64_t b : site_blocks) ++block_sites[b];
  std::vector<std::uint64_t> order;
  for (const auto& [id, n] : block_sites) order.push_back(id);
  std::sort(order.begin(), order.end(), [&](std::uint64_t x, std::uint64_t y) {
    const std::uint64_t hx = mix(x ^ seed), hy = mix(y ^ seed);
    return hx != hy ? hx < hy : x < y;
  });
  const double total = static_cast<double>(site_blocks.size());
  double removed = 0;
  std::vector<std::uint64_t> gone;
  for (std::uint64_t id : order) {
    const double n = static_cast<double>(block_sites[id]);
    if (std::abs(total - removed - n - keep_share * total) > std::abs(total - removed - keep_share * total)) break;
    removed += n;
    gone.push_back(id);
  }
  return gone;
}

double lattice_solid_fraction(const SheetSpec& sheet, bool plate_model) {
  if (!plate_model) return M_PI / (3.0 * std::sqrt(2.0));
  const SheetLayout l = sheet_layout(sheet);
  return (sheet.thickness / l.layers) / (sheet.diameter * std::sqrt(2.0 / 3.0));
}

RidgeResult add_ridge(const SheetSpec& sheet, const RidgeSpec& r, double draft, bool plate_model, HostState& s) {
  const double d = sheet.diameter, rad = 0.5 * d, h = sheet.thickness;
  const double hc = r.consolidated_thickness > 0 ? r.consolidated_thickness : h;
  const double b = r.block_size > 0 ? r.block_size : h;
  if (!(r.distance > 0 && r.distance < sheet.length))
    throw std::invalid_argument(key("distance") +
                                "the ridge's axis must cross the sheet (0 < distance < sheet.length)");
  if (!(std::abs(r.angle_deg) < 60)) throw std::invalid_argument(key("angle_deg") + "within +-60 degrees");
  if (!(hc >= h)) throw std::invalid_argument(key("consolidated_thickness") + "at least the sheet's thickness");
  const double z_water = draft;                // the waterline in the sheet's frame (bottom face at 0)
  const double z_ctop = h - hc;                // the consolidated layer's bottom
  const double z_kb = z_water - r.keel_depth;  // the keel's bottom
  if (!(z_kb < z_ctop - d))
    throw std::invalid_argument(key("keel_depth") +
                                "the keel must reach at least a particle diameter below the "
                                "consolidated layer (" +
                                std::to_string(z_water - z_ctop + d) + " m below the waterline)");
  if (!(r.keel_slope_deg > 5 && r.keel_slope_deg <= 90))
    throw std::invalid_argument(key("keel_slope_deg") + "in (5, 90]");
  if (!(r.keel_bottom_width >= 0)) throw std::invalid_argument(key("keel_bottom_width") + "non-negative");
  if (!(r.sail_height >= 0)) throw std::invalid_argument(key("sail_height") + "non-negative");
  if (!(r.sail_slope_deg > 5 && r.sail_slope_deg <= 90))
    throw std::invalid_argument(key("sail_slope_deg") + "in (5, 90]");
  if (!(b >= 2 * d)) throw std::invalid_argument(key("block_size") + "at least two particle diameters");
  const double phi = lattice_solid_fraction(sheet, plate_model);
  const double keep_share = (1.0 - r.porosity) / phi;
  if (!(r.porosity > 0 && r.porosity < 1) || keep_share > 1.0)
    throw std::invalid_argument(key("porosity") + "in (" + std::to_string(std::max(0.0, 1.0 - phi)) +
                                ", 1): the lattice itself holds ice of solid fraction " + std::to_string(phi));

  const SheetLayout lay = sheet_layout(sheet);
  const double row = d * std::sqrt(3.0) / 2.0, layer = d * std::sqrt(2.0 / 3.0);
  const double e = 0.5 * (h - (lay.layers - 1) * layer);
  const double per_layer = h / lay.layers;  // each particle's share of a column's mass (plate model)
  const double ta = std::tan(r.keel_slope_deg * M_PI / 180.0), tb = std::tan(r.sail_slope_deg * M_PI / 180.0);
  const double w_top = r.keel_bottom_width + 2.0 * (z_ctop - z_kb) / ta;
  const double a = r.angle_deg * M_PI / 180.0, ca = std::cos(a), sa = std::sin(a);
  const SheetFrame frame = sheet_frame(sheet);

  RidgeResult out;
  out.keel_top_width = w_top;
  out.keel_depth = r.keel_depth;
  out.consolidated_draft_bottom = z_water - z_ctop;
  // The cross-section's area (trapezoid), per metre along the axis.
  out.keel_volume_per_m = 0.5 * (w_top + r.keel_bottom_width) * (z_ctop - z_kb);

  enum Part { kConsolidated, kKeel, kSail };
  struct Site {
    physics::Vec3 local;  // (along, across, z) in the sheet's frame
    Part part;
    std::uint64_t block;
  };
  std::vector<Site> sites;
  const int k_lo = static_cast<int>(std::floor((z_kb - e) / layer)) - 1;
  const int k_hi = lay.layers - 1 + (r.sail_height > 0 ? static_cast<int>(std::ceil(r.sail_height / layer)) + 1 : 0);
  const BlockSeeds seeds{b, r.seed};
  long long rubble_keel = 0, rubble_sail = 0;
  for (int k = k_lo; k <= k_hi; ++k) {
    if (k >= 0 && k < lay.layers) continue;  // the sheet's own layers
    const int parity = ((k % 2) + 2) % 2;
    const double ox = parity ? 0.5 * d : 0.0, oy = parity ? row / 3.0 : 0.0;
    const double z = e + k * layer;
    for (int j = 0; j < lay.ny; ++j) {
      const double shift = std::fmod(((j % 2) ? 0.5 * d : 0.0) + ox, d);
      const int count = static_cast<int>(std::floor((sheet.length - shift) / d + 1e-9));
      for (int i = 0; i < count; ++i) {
        const double u = sheet.offset_along + rad + shift + i * d, v = sheet.offset_across + rad + oy + j * row;
        const double sn = std::abs((u - r.distance) * ca + (v - 0.5 * sheet.width) * sa);  // from the axis
        Part part;
        // A site stands for its lattice cell (a layer high): it belongs to the part that holds
        // its centre, so that the parts' cells tile the asked shapes without bias.
        if (k < 0 && z >= z_ctop) {
          if (sn > 0.5 * w_top) continue;
          part = kConsolidated;
        } else if (k < 0) {
          if (z < z_kb || sn > 0.5 * r.keel_bottom_width + (z - z_kb) / ta) continue;
          part = kKeel;
        } else {
          if (z > h + r.sail_height || sn > (h + r.sail_height - z) / tb) continue;
          part = kSail;
        }
        const std::uint64_t blk = part == kConsolidated ? 0 : seeds.nearest(u, v, z);
        sites.push_back({{u, v, z}, part, blk});
        (part == kKeel ? rubble_keel : rubble_sail) += part != kConsolidated;
      }
    }
  }
  if (rubble_keel == 0) throw std::invalid_argument(key("keel_depth") + "the keel holds no particle");

  // Porosity: whole blocks removed in a random order until the rubble keeps its share.
  std::vector<std::uint64_t> rubble_blocks;
  for (const Site& st : sites)
    if (st.part != kConsolidated) rubble_blocks.push_back(st.block);
  std::unordered_map<std::uint64_t, bool> gone;
  for (std::uint64_t id : blocks_to_remove(rubble_blocks, keep_share, r.seed)) gone[id] = true;

  // Append the kept sites; the sheet and the consolidated layer are one body (group -1), each
  // block its own.
  std::vector<long long> group(s.size(), -1);
  std::unordered_map<std::uint64_t, long long> block_number;
  long long keel_kept = 0;
  for (const Site& st : sites) {
    if (st.part != kConsolidated && gone.count(st.block)) continue;
    const double u = st.local.x, v = st.local.y;
    const physics::Vec3 x{sheet.origin.x + u * frame.along.x + v * frame.across.x,
                          sheet.origin.y + u * frame.along.y + v * frame.across.y, sheet.origin.z + st.local.z};
    const int idx = s.add_particle(x);
    // Buoyancy slab of the particle's mass share (plate model): h / L, centred.
    s.slab_lo[idx] = s.slab_hi[idx] = static_cast<float>(0.5 * per_layer);
    if (st.part == kConsolidated) {
      group.push_back(-1);
      ++out.consolidated;
    } else {
      const auto it = block_number.emplace(st.block, static_cast<long long>(block_number.size())).first;
      group.push_back(it->second);
      if (st.part == kKeel) {
        ++out.keel;
        ++keel_kept;
      } else {
        ++out.sail;
      }
    }
  }
  {
    std::unordered_map<std::uint64_t, bool> keel_block, sail_block;
    for (const Site& st : sites)
      if (st.part != kConsolidated && !gone.count(st.block))
        (st.part == kKeel ? keel_block : sail_block)[st.block] = true;
    out.keel_blocks = static_cast<int>(keel_block.size());
    out.sail_blocks = static_cast<int>(sail_block.size());
  }
  out.keel_porosity = 1.0 - phi * static_cast<double>(keel_kept) / static_cast<double>(rubble_keel);

  s.bonds.clear();
  s.bond_state.clear();
  bond_touching(s, 0, d * (1.0 + 1e-6));
  std::vector<BondPair> kept;
  std::vector<physics::BondState> kept_state;
  for (std::size_t k = 0; k < s.bonds.size(); ++k)
    if (group[s.bonds[k].i] == group[s.bonds[k].j]) {
      kept.push_back(s.bonds[k]);
      kept_state.push_back(s.bond_state[k]);
    }
  s.bonds.swap(kept);
  s.bond_state.swap(kept_state);
  return out;
}

}  // namespace icedem
