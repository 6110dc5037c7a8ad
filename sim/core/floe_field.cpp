#include "sim/core/floe_field.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace icedem {

namespace {

// splitmix64: a documented, portable stream (the same floes on every platform for a seed).
struct Stream {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

std::string key(const char* k) { return std::string("key 'sheet.floes.") + k + "': "; }

// The seed lattice over the sheet's plan frame (u along, v across), with a border of two
// spacings so that every point of the sheet has all its candidate seeds.
struct SeedLattice {
  double a, row, u0, v0;
  int nu, nv;
  std::vector<double> u, v;  // seed positions, row-major
  int at(int i, int j) const { return j * nu + i; }

  SeedLattice(double spacing, double length, double width, double irregularity, Stream& rng)
      : a(spacing), row(spacing * std::sqrt(3.0) / 2.0), u0(-2 * spacing), v0(-2 * row) {
    nu = static_cast<int>(std::ceil((length + 4 * a) / a)) + 1;
    nv = static_cast<int>(std::ceil((width + 4 * row) / row)) + 1;
    u.resize(static_cast<std::size_t>(nu) * nv);
    v.resize(u.size());
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) {
        // A point uniform in the disc of radius irregularity x a (area-uniform radius).
        const double r = irregularity * a * std::sqrt(rng.uniform()), t = 2.0 * M_PI * rng.uniform();
        const std::size_t k = static_cast<std::size_t>(at(i, j));
        u[k] = u0 + (i + ((j % 2) ? 0.5 : 0.0)) * a + r * std::cos(t);
        v[k] = v0 + j * row + r * std::sin(t);
      }
  }

  // The nearest seed to (pu, pv) and the distance from the point to its cell's edge (the
  // bisector with the next seed: (|p-t|^2 - |p-s|^2) / 2|t-s|). Seeds move at most a/2, so the
  // nearest lies within two rows and two columns of the lattice point nearest to p.
  void nearest(double pu, double pv, int& seed, double& edge) const {
    const int j0 = static_cast<int>(std::lround((pv - v0) / row));
    int cand[36];
    int n = 0;
    for (int j = std::max(0, j0 - 2); j <= std::min(nv - 1, j0 + 2); ++j) {
      const int i0 = static_cast<int>(std::lround((pu - u0) / a - ((j % 2) ? 0.5 : 0.0)));
      for (int i = std::max(0, i0 - 2); i <= std::min(nu - 1, i0 + 2) && n < 36; ++i) cand[n++] = at(i, j);
    }
    seed = -1;
    double best = 1e300;
    for (int c = 0; c < n; ++c) {
      const double du = pu - u[cand[c]], dv = pv - v[cand[c]], d2 = du * du + dv * dv;
      if (d2 < best) best = d2, seed = cand[c];
    }
    edge = 1e300;
    for (int c = 0; c < n; ++c) {
      if (cand[c] == seed) continue;
      const double du = pu - u[cand[c]], dv = pv - v[cand[c]], d2 = du * du + dv * dv;
      const double tu = u[cand[c]] - u[seed], tv = v[cand[c]] - v[seed];
      edge = std::min(edge, (d2 - best) / (2.0 * std::sqrt(tu * tu + tv * tv)));
    }
  }
};

}  // namespace

double floe_seed_spacing(const FloeFieldSpec& f) {
  // Hexagonal cell area sqrt(3)/2 a^2 = A_f / c.
  const double cell = M_PI * f.mean_diameter * f.mean_diameter / 4.0 / f.concentration;
  return std::sqrt(2.0 * cell / std::sqrt(3.0));
}

FloeFieldResult break_into_floes(const SheetSpec& sheet, const FloeFieldSpec& f, int first, HostState& s) {
  const double d = sheet.diameter;
  if (!(f.concentration > 0 && f.concentration <= 1)) throw std::invalid_argument(key("concentration") + "in (0, 1]");
  if (!(f.irregularity >= 0 && f.irregularity <= 0.5))
    throw std::invalid_argument(key("irregularity") + "in [0, 0.5] (a share of the seed spacing)");
  if (!(f.mean_diameter >= 4 * d))
    throw std::invalid_argument(key("mean_diameter") + std::to_string(f.mean_diameter) +
                                " m; a floe needs at least 4 particle diameters (" + std::to_string(4 * d) + " m)");
  const double from = std::max(0.0, f.from), to = std::min(sheet.length, f.to);
  if (!(to - from >= 2 * d))
    throw std::invalid_argument(key("from") +
                                "the broken region [from, to] must cover at least two particles of the sheet");
  const double half_channel = 0.5 * std::min(sheet.width, f.channel_width);
  if (!(2 * half_channel >= 2 * d))
    throw std::invalid_argument(key("channel_width") + "at least two particle diameters");

  const SheetLayout lay = sheet_layout(sheet);
  const double layer = d * std::sqrt(2.0 / 3.0);
  const double e = 0.5 * (sheet.thickness - (lay.layers - 1) * layer);
  const double tmin = f.thickness_min > 0 ? f.thickness_min : sheet.thickness;
  const double tmax = f.thickness_max > 0 ? f.thickness_max : sheet.thickness;
  const double per_layer = sheet.thickness / lay.layers;  // each layer's share of the column's mass
  if (!(tmin <= tmax) || !(tmax <= sheet.thickness * (1 + 1e-9)))
    throw std::invalid_argument(key("thickness_min") + "thickness_min <= thickness_max <= sheet.thickness required");
  if (tmin < 0.5 * per_layer)
    throw std::invalid_argument(key("thickness_min") + std::to_string(tmin) + " m is below half a layer (" +
                                std::to_string(per_layer) + " m) of this sheet");

  Stream rng{f.seed * 0x2545F4914F6CDD1Dull + 1};
  const double a = floe_seed_spacing(f);
  const SeedLattice seeds(a, sheet.length, sheet.width, f.irregularity, rng);
  // Each seed's floe thickness in whole layers: n = round(h L / H), at least one.
  std::vector<int> layers_of(seeds.u.size());
  for (auto& n : layers_of) {
    const double h = tmin + (tmax - tmin) * rng.uniform();
    n = std::clamp(static_cast<int>(std::lround(h / per_layer)), 1, lay.layers);
  }

  const SheetFrame frame = sheet_frame(sheet);
  const int n = static_cast<int>(s.size());
  std::vector<int> seed_of(n, -1);
  std::vector<double> edge(n, 0.0);
  std::vector<int> layer_of(n, 0);
  std::vector<double> region_edges;
  for (int i = first; i < n; ++i) {
    const physics::Vec3 l = frame.to_local(sheet, s.x[i]);
    layer_of[i] = static_cast<int>(std::lround((l.z - e) / layer));
    const double across = std::abs(l.y - 0.5 * sheet.width);
    if (l.x < from || l.x > to || across > half_channel) continue;
    int k;
    double dist;
    seeds.nearest(l.x, l.y, k, dist);
    // Where the region meets the level ice inside the sheet, that edge is a floe edge too.
    if (from > 0) dist = std::min(dist, l.x - from);
    if (to < sheet.length) dist = std::min(dist, to - l.x);
    if (half_channel < 0.5 * sheet.width) dist = std::min(dist, half_channel - across);
    seed_of[i] = k;
    edge[i] = dist;
    region_edges.push_back(dist);
  }
  if (region_edges.empty()) throw std::invalid_argument(key("from") + "the broken region holds no particle");

  // The gap: the edge distance that keeps the concentration's share of the region's particles.
  FloeFieldResult r;
  std::vector<double>& sorted = region_edges;
  std::sort(sorted.begin(), sorted.end(), std::greater<double>());
  const std::size_t keep_n = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::llround(f.concentration * sorted.size())), 1, sorted.size());
  r.gap = keep_n == sorted.size() ? -1.0 : sorted[keep_n - 1];
  std::vector<char> keep(n, 1);
  for (int i = first; i < n; ++i) {
    if (seed_of[i] < 0) continue;
    if (keep_n < sorted.size() && edge[i] < r.gap) keep[i] = 0;
    if (layer_of[i] >= layers_of[seed_of[i]]) keep[i] = 0;
  }

  // Renumber what is kept; bonds only inside one floe (the level ice outside counts as one).
  std::vector<int> new_of(n, -1);
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (keep[i]) new_of[i] = m++;
  HostState t;
  t.resize(m);
#define ICEDEM_KEEP(name, T, init, use, rw, doc) \
  for (int i = 0; i < n; ++i)                    \
    if (keep[i]) t.name[new_of[i]] = s.name[i];
  ICEDEM_PARTICLE_FIELDS(ICEDEM_KEEP)
#undef ICEDEM_KEEP
  for (std::size_t b = 0; b < s.bonds.size(); ++b) {
    const BondPair& p = s.bonds[b];
    if (!keep[p.i] || !keep[p.j] || seed_of[p.i] != seed_of[p.j]) continue;
    t.bonds.push_back({new_of[p.i], new_of[p.j], p.rest});
    t.bond_state.push_back(s.bond_state[b]);
  }
  t.finalize_bonds();

  // Floes numbered in order of first particle; the top kept layer's buoyancy slab ends the
  // column at n H / L (each layer's share of the plate's mass).
  std::vector<int> floe_id(seeds.u.size(), -1);
  r.floe_of.assign(m, -1);
  r.thinner_by.assign(m, 0.f);
  double region_before = 0, region_after = 0, thick_sum = 0;
  for (int i = first; i < n; ++i) {
    if (seed_of[i] < 0) continue;
    // The plan's cover, counted in the bottom layer (which every floe keeps).
    if (layer_of[i] == 0) region_before += 1;
    if (!keep[i]) continue;
    if (layer_of[i] == 0) region_after += 1;
    const int k = seed_of[i], j = new_of[i];
    if (floe_id[k] < 0) {
      floe_id[k] = r.floes++;
      thick_sum += layers_of[k] * per_layer;
      r.layers_min = r.floes == 1 ? layers_of[k] : std::min(r.layers_min, layers_of[k]);
      r.layers_max = std::max(r.layers_max, layers_of[k]);
    }
    r.floe_of[j] = floe_id[k];
    r.thinner_by[j] = static_cast<float>((lay.layers - layers_of[k]) * per_layer);
    if (layers_of[k] < lay.layers && layer_of[i] == layers_of[k] - 1)
      t.slab_hi[j] = static_cast<float>(layers_of[k] * per_layer - e - (layers_of[k] - 1) * layer);
  }
  r.concentration = region_after / region_before;
  r.thickness_mean = r.floes ? thick_sum / r.floes : 0.0;

  // Mean plan area of the floes whose whole cell lies inside the region and the sheet (its
  // seed 1.5 spacings inside: a cell reaches at most 0.58 + 0.5 spacings from its seed),
  // as bottom-layer particles x the column's plan area.
  const double column = std::sqrt(3.0) / 2.0 * d * d;
  std::vector<double> bottom(seeds.u.size(), 0.0);
  for (int i = first; i < n; ++i)
    if (seed_of[i] >= 0 && keep[i] && layer_of[i] == 0) bottom[seed_of[i]] += 1;
  double area_sum = 0;
  int interior = 0;
  for (std::size_t k = 0; k < seeds.u.size(); ++k) {
    const double u = seeds.u[k], v = seeds.v[k];
    if (u < from + 1.5 * a || u > to - 1.5 * a || std::abs(v - 0.5 * sheet.width) > half_channel - 1.5 * a) continue;
    if (floe_id[k] < 0) continue;
    area_sum += bottom[k] * column;
    ++interior;
  }
  r.mean_area = interior ? area_sum / interior : 0.0;
  s = std::move(t);
  return r;
}

}  // namespace icedem
