#include "sim/core/sheet_builder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace icedem {

SheetLayout sheet_layout(const SheetSpec& spec) {
  if (!(spec.diameter > 0) || !(spec.length > 0) || !(spec.width > 0) || !(spec.thickness > 0))
    throw std::invalid_argument("sheet length, width, thickness and particle diameter must be positive");
  const double d = spec.diameter;
  if (spec.thickness < d) throw std::invalid_argument("particle diameter is larger than the ice thickness");
  // Counts in floating point first: a sheet of more than 1e7 particles along a side, or more than
  // 2e9 in all, cannot be indexed (32-bit particle indices) and is refused before any int cast.
  const double fx = std::floor(spec.length / d + 1e-9), fy = std::floor(spec.width / (d * std::sqrt(3.0) / 2.0) + 1e-9);
  const double fl = 1 + std::floor((spec.thickness - d) / (d * std::sqrt(2.0 / 3.0)) + 1e-9);
  if (!(fx <= 1e7) || !(fy <= 1e7) || !(fx * fy * fl <= 2e9)) {
    char b[256];
    std::snprintf(b, sizeof b,
                  "keys 'sheet.length', 'sheet.width', 'sheet.particle_diameter': %.4g m x %.4g m at D = %.4g m gives "
                  "about %.3g particles; icedem indexes at most 2e9 (and 1e7 along a side)",
                  spec.length, spec.width, d, fx * fy * fl);
    throw std::invalid_argument(b);
  }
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
  if (n - first < 2) {
    s.finalize_bonds();
    return;
  }
  // A dense grid over the particles' bounding box, filled by a counting sort. Cells are at
  // least `reach` wide, so every pair within reach lies in neighbouring cells; they widen
  // for sparse sets so that there are about as many cells as particles.
  physics::Vec3 lo = s.x[first], hi = s.x[first];
  for (int i = first; i < n; ++i) {
    lo = {std::min(lo.x, s.x[i].x), std::min(lo.y, s.x[i].y), std::min(lo.z, s.x[i].z)};
    hi = {std::max(hi.x, s.x[i].x), std::max(hi.y, s.x[i].y), std::max(hi.z, s.x[i].z)};
  }
  const double count = n - first;
  const double volume = (hi.x - lo.x + reach) * (hi.y - lo.y + reach) * (hi.z - lo.z + reach);
  const double cell = std::max(reach, std::cbrt(volume / count));
  const long long nx = static_cast<long long>((hi.x - lo.x) / cell) + 1;
  const long long ny = static_cast<long long>((hi.y - lo.y) / cell) + 1;
  const long long nz = static_cast<long long>((hi.z - lo.z) / cell) + 1;
  auto coord = [&](const physics::Vec3& x) {
    return std::array<long long, 3>{std::min(nx - 1, static_cast<long long>((x.x - lo.x) / cell)),
                                    std::min(ny - 1, static_cast<long long>((x.y - lo.y) / cell)),
                                    std::min(nz - 1, static_cast<long long>((x.z - lo.z) / cell))};
  };
  auto index = [&](long long cx, long long cy, long long cz) { return (cz * ny + cy) * nx + cx; };
  std::vector<long long> start(static_cast<std::size_t>(nx * ny * nz) + 1, 0);
  std::vector<int> members(static_cast<std::size_t>(n - first));
  for (int i = first; i < n; ++i) {
    const auto c = coord(s.x[i]);
    ++start[static_cast<std::size_t>(index(c[0], c[1], c[2])) + 1];
  }
  for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
  {
    std::vector<long long> cursor(start.begin(), start.end() - 1);
    for (int i = first; i < n; ++i) {
      const auto c = coord(s.x[i]);
      members[static_cast<std::size_t>(cursor[static_cast<std::size_t>(index(c[0], c[1], c[2]))]++)] = i;
    }
  }
  s.bonds.reserve(s.bonds.size() + 6 * static_cast<std::size_t>(n - first));
  s.bond_state.reserve(s.bonds.capacity());
  const double r2 = reach * reach;
  for (int i = first; i < n; ++i) {
    const auto c = coord(s.x[i]);
    for (long long z = std::max(0LL, c[2] - 1); z <= std::min(nz - 1, c[2] + 1); ++z)
      for (long long y = std::max(0LL, c[1] - 1); y <= std::min(ny - 1, c[1] + 1); ++y)
        for (long long x = std::max(0LL, c[0] - 1); x <= std::min(nx - 1, c[0] + 1); ++x) {
          const std::size_t k = static_cast<std::size_t>(index(x, y, z));
          for (long long m = start[k]; m < start[k + 1]; ++m) {
            const int j = members[static_cast<std::size_t>(m)];
            if (j <= i) continue;
            const double d2 = physics::norm2(s.x[j] - s.x[i]);
            if (d2 < r2) s.add_bond(i, j, std::sqrt(d2));
          }
        }
  }
  s.finalize_bonds();
}

SheetFrame sheet_frame(const SheetSpec& spec) {
  const double a = spec.orientation_deg * M_PI / 180.0;
  return {{std::cos(a), std::sin(a), 0.0}, {-std::sin(a), std::cos(a), 0.0}};
}

std::array<physics::Vec3, 4> sheet_corners(const SheetSpec& spec) {
  const SheetFrame f = sheet_frame(spec);
  const physics::Vec3 l = spec.length * f.along, w = spec.width * f.across;
  return {spec.origin, spec.origin + l, spec.origin + w, spec.origin + l + w};
}

physics::Vec3 SheetFrame::to_local(const SheetSpec& spec, physics::Vec3 x) const {
  const physics::Vec3 d = x - spec.origin;
  return {physics::dot(d, along), physics::dot(d, across), d.z};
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
        pos.push_back({spec.origin.x + spec.offset_along + r + shift + i * d,
                       spec.origin.y + spec.offset_across + r + oy + j * row, spec.origin.z + e + k * layer});
        lo.push_back(below);
        hi.push_back(above);
      }
    }
  }
  // Rotated into the scene's plan about the origin corner (bonds are lengths: unchanged).
  if (spec.orientation_deg != 0.0) {
    const SheetFrame f = sheet_frame(spec);
    for (auto& x : pos) {
      const double u = x.x - spec.origin.x, v = x.y - spec.origin.y;
      x = {spec.origin.x + u * f.along.x + v * f.across.x, spec.origin.y + u * f.along.y + v * f.across.y, x.z};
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
  const SheetFrame f = sheet_frame(spec);
  for (std::size_t i = first; i < s.size(); ++i) {
    const physics::Vec3 l = f.to_local(spec, s.x[i]);
    const double x = l.x, y = l.y;
    if (b.drive_band > 0 && x < b.drive_band) s.flags[i] |= kParticleDriven;
    if (b.edge_band > 0 && (y < b.edge_band || y > spec.width - b.edge_band)) {
      s.anchor[i] = s.x[i];
      s.edge_normal[i] = physics::to_f((y < b.edge_band ? -1.0 : 1.0) * f.across);  // outward
    }
  }
}

}  // namespace icedem
