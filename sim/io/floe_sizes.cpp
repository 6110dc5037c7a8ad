#include "sim/io/floe_sizes.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <unordered_map>

namespace icedem::io {

double plan_area_per_particle(double diameter, int layers) {
  return std::sqrt(3.0) / 2.0 * diameter * diameter / std::max(1, layers);
}

int floe_min_particles(double diameter, double thickness, int layers) {
  return std::max(2, static_cast<int>(std::ceil(thickness * thickness / plan_area_per_particle(diameter, layers))));
}

std::vector<FloeSize> measure_floes(const std::vector<int>& label, const HostState& s, double particle_mass,
                                    double diameter, int layers, physics::Vec3 drift, long long* parent_particles) {
  const double len = std::hypot(drift.x, drift.y);
  const double ux = len > 0 ? drift.x / len : 1.0, uy = len > 0 ? drift.y / len : 0.0;
  struct Acc {
    int n = 0;
    bool parent = false;
    double lo_a = 1e300, hi_a = -1e300, lo_c = 1e300, hi_c = -1e300, sx = 0, sy = 0;
  };
  std::unordered_map<int, Acc> acc;
  const std::size_t n = std::min(label.size(), s.size());
  for (std::size_t k = 0; k < n; ++k) {
    Acc& a = acc[label[k]];
    const physics::Vec3 x = s.x[k];
    const double along = ux * x.x + uy * x.y, across = -uy * x.x + ux * x.y;
    ++a.n;
    a.lo_a = std::min(a.lo_a, along), a.hi_a = std::max(a.hi_a, along);
    a.lo_c = std::min(a.lo_c, across), a.hi_c = std::max(a.hi_c, across);
    a.sx += x.x, a.sy += x.y;
    const bool held = (s.flags[k] & (kParticleFixed | kParticleDriven)) != 0;
    const bool edge = k < s.edge_normal.size() &&
                      (s.edge_normal[k].x != 0.f || s.edge_normal[k].y != 0.f || s.edge_normal[k].z != 0.f);
    if (held || edge) a.parent = true;
  }
  const double column = plan_area_per_particle(diameter, layers);
  std::vector<FloeSize> out;
  long long parent = 0;
  for (const auto& [l, a] : acc) {
    if (a.parent) {
      parent += a.n;
      continue;
    }
    FloeSize f;
    f.label = l;
    f.particles = a.n;
    f.mass_kg = a.n * particle_mass;
    f.area_m2 = a.n * column;
    f.along_m = a.hi_a - a.lo_a + diameter;
    f.across_m = a.hi_c - a.lo_c + diameter;
    f.x = a.sx / a.n, f.y = a.sy / a.n;
    out.push_back(f);
  }
  std::sort(out.begin(), out.end(), [](const FloeSize& a, const FloeSize& b) {
    return a.particles != b.particles ? a.particles > b.particles : a.label < b.label;
  });
  if (parent_particles) *parent_particles = parent;
  return out;
}

FloeSummary summarise_floes(const std::vector<FloeSize>& floes, int min_particles, long long parent_particles) {
  FloeSummary s;
  s.min_particles = min_particles;
  s.parent_particles = parent_particles;
  std::vector<double> along;
  double mass = 0, mass_along = 0, across = 0, area = 0;
  for (const auto& f : floes) {
    if (f.particles < min_particles) {
      ++s.rubble_pieces;
      s.rubble_particles += f.particles;
      continue;
    }
    along.push_back(f.along_m);
    across += f.across_m;
    area += f.area_m2;
    mass += f.mass_kg;
    mass_along += f.mass_kg * f.along_m;
    s.largest_mass_kg = std::max(s.largest_mass_kg, f.mass_kg);
  }
  s.floes = static_cast<int>(along.size());
  if (along.empty()) return s;
  double sum = 0;
  for (double a : along) sum += a;
  s.along_mean = sum / along.size();
  std::sort(along.begin(), along.end());
  const std::size_t m = along.size();
  s.along_median = m % 2 ? along[m / 2] : 0.5 * (along[m / 2 - 1] + along[m / 2]);
  s.along_mass_weighted = mass_along / mass;
  s.across_mean = across / m;
  s.area_mean = area / m;
  return s;
}

std::string write_floes_csv(const std::string& path, const std::vector<FloeSize>& floes) {
  std::ofstream f(path);
  f << "label,particles,mass_kg,area_m2,along_m,across_m,x_m,y_m\n";
  for (const auto& e : floes)
    f << e.label << ',' << e.particles << ',' << e.mass_kg << ',' << e.area_m2 << ',' << e.along_m << ',' << e.across_m
      << ',' << e.x << ',' << e.y << '\n';
  f.flush();
  return f ? "" : "cannot write " + path;
}

}  // namespace icedem::io
