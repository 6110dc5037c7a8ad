#include "sim/core/sheet_builder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace icedem {

SheetLayout sheet_layout(const SheetSpec& spec) {
  if (!(spec.diameter > 0) || !(spec.length > 0) || !(spec.width > 0) || !(spec.thickness > 0))
    throw std::invalid_argument("sheet length, width, thickness and particle diameter must be positive");
  const double d = spec.diameter;
  if (spec.thickness < d) throw std::invalid_argument("particle diameter is larger than the ice thickness");
  SheetLayout l{};
  l.nx = static_cast<int>(std::floor(spec.length / d + 1e-9));
  l.ny = static_cast<int>(std::floor(spec.width / (d * std::sqrt(3.0) / 2.0) + 1e-9));
  l.layers = 1 + static_cast<int>(std::floor((spec.thickness - d) / (d * std::sqrt(2.0 / 3.0)) + 1e-9));
  if (l.nx < 1 || l.ny < 1) throw std::invalid_argument("sheet smaller than one particle");
  return l;
}

namespace {
// Spheres in a row whose first centre sits at r + shift: all of them inside [0, L].
int row_count(const SheetSpec& spec, double shift) {
  return static_cast<int>(std::floor((spec.length - shift) / spec.diameter + 1e-9));
}
}  // namespace

long long sheet_particle_count(const SheetSpec& spec) {
  const SheetLayout l = sheet_layout(spec);
  const double d = spec.diameter;
  long long n = 0;
  for (int k = 0; k < l.layers; ++k)
    for (int j = 0; j < l.ny; ++j)
      n += row_count(spec, std::fmod(((j % 2) ? 0.5 * d : 0.0) + ((k % 2) ? 0.5 * d : 0.0), d));
  return n;
}

void bond_touching(HostState& s, int first, double reach) {
  const int n = static_cast<int>(s.size());
  auto key = [reach](const physics::Vec3& x) {
    const long long cx = static_cast<long long>(std::floor(x.x / reach));
    const long long cy = static_cast<long long>(std::floor(x.y / reach));
    const long long cz = static_cast<long long>(std::floor(x.z / reach));
    return std::array<long long, 3>{cx, cy, cz};
  };
  auto hash = [](long long a, long long b, long long c) {
    return (a * 73856093LL) ^ (b * 19349663LL) ^ (c * 83492791LL);
  };
  std::unordered_multimap<long long, int> cells;
  cells.reserve(static_cast<std::size_t>(n - first) * 2);
  for (int i = first; i < n; ++i) {
    auto k = key(s.x[i]);
    cells.emplace(hash(k[0], k[1], k[2]), i);
  }
  const double r2 = reach * reach;
  for (int i = first; i < n; ++i) {
    auto k = key(s.x[i]);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          auto range = cells.equal_range(hash(k[0] + dx, k[1] + dy, k[2] + dz));
          for (auto it = range.first; it != range.second; ++it) {
            const int j = it->second;
            if (j <= i) continue;
            const auto kj = key(s.x[j]);
            if (kj[0] != k[0] + dx || kj[1] != k[1] + dy || kj[2] != k[2] + dz) continue;  // hash clash
            const double d2 = physics::norm2(s.x[j] - s.x[i]);
            if (d2 < r2) s.add_bond(i, j, std::sqrt(d2));
          }
        }
  }
  s.finalize_bonds();
}

int build_sheet(const SheetSpec& spec, HostState& s) {
  const SheetLayout l = sheet_layout(spec);
  const double d = spec.diameter, r = 0.5 * d;
  const double row = d * std::sqrt(3.0) / 2.0, layer = d * std::sqrt(2.0 / 3.0);
  const int first = static_cast<int>(s.size());
  // Layers centred in the thickness: e = (h - (n-1) s)/2 >= R from each face.
  const double e = 0.5 * (spec.thickness - (l.layers - 1) * layer);
  std::vector<physics::Vec3> pos;
  std::vector<float> lo, hi;
  pos.reserve(static_cast<std::size_t>(l.nx) * l.ny * l.layers);
  for (int k = 0; k < l.layers; ++k) {
    // B layers sit over the triangle centres (d/2, row/3) of the A layer below.
    const double ox = (k % 2) ? 0.5 * d : 0.0;
    const double oy = (k % 2) ? row / 3.0 : 0.0;
    for (int j = 0; j < l.ny; ++j) {
      const double shift = std::fmod(((j % 2) ? 0.5 * d : 0.0) + ox, d);  // keeps rows in [0, L)
      const int count = row_count(spec, shift);
      // The slab boundaries: the faces, and midway between layers.
      const float below = static_cast<float>(k == 0 ? e : 0.5 * layer);
      const float above = static_cast<float>(k == l.layers - 1 ? e : 0.5 * layer);
      for (int i = 0; i < count; ++i) {
        pos.push_back({spec.origin.x + r + shift + i * d, spec.origin.y + r + oy + j * row,
                       spec.origin.z + e + k * layer});
        lo.push_back(below);
        hi.push_back(above);
      }
    }
  }
  s.resize(first + pos.size());
  std::copy(pos.begin(), pos.end(), s.x.begin() + first);
  std::copy(lo.begin(), lo.end(), s.slab_lo.begin() + first);
  std::copy(hi.begin(), hi.end(), s.slab_hi.begin() + first);
  bond_touching(s, first, d * (1.0 + 1e-6));
  return first;
}

void mark_boundaries(const SheetSpec& spec, const SheetBoundaries& b, int first, HostState& s) {
  if (b.drive_band < 0 || b.edge_band < 0) throw std::invalid_argument("boundary bands must not be negative");
  for (std::size_t i = first; i < s.size(); ++i) {
    const double x = s.x[i].x - spec.origin.x, y = s.x[i].y - spec.origin.y;
    if (b.drive_band > 0 && x < b.drive_band) s.flags[i] |= kParticleDriven;
    if (b.edge_band > 0 && (y < b.edge_band || y > spec.width - b.edge_band)) {
      s.anchor[i] = s.x[i];
      s.edge_normal[i] = {0.f, 1.f, 0.f};
    }
  }
}

}  // namespace icedem
