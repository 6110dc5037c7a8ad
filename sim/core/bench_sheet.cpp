#include "sim/core/bench_sheet.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace icedem {

BenchSheet make_bench_sheet(long long particles, unsigned seed) {
  if (particles < 100) throw std::invalid_argument("benchmark sheet needs at least 100 particles");
  BenchSheet b;
  b.spec.diameter = 0.25;
  b.spec.thickness = 0.5;
  const double per_area = 2.0 / (0.25 * 0.25 * std::sqrt(3.0) / 2.0);  // two layers
  const double area = static_cast<double>(particles) / per_area;
  b.spec.length = std::sqrt(area / 0.9);
  b.spec.width = 0.9 * b.spec.length;
  build_sheet(b.spec, b.state);
  // Shear bands across x at y = W/3 and 2W/3 tear the sheet; small noise excites all modes.
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (std::size_t i = 0; i < b.state.size(); ++i) {
    const double y = b.state.x[i].y / b.spec.width;
    const double u = (y < 1.0 / 3.0) ? 0.5 : (y < 2.0 / 3.0 ? -0.5 : 0.5);
    b.state.v[i] = {u + noise(rng), noise(rng), noise(rng)};
  }
  IceMaterial ice;
  ice.density = 930.0;
  ice.flexural_strength = 0.85e6;
  ice.compressive_strength = 2.0e6;
  NumericsSettings num;
  num.gravity = {0, 0, 0};
  b.params = make_params(ice, b.spec.diameter, num, b.state);
  return b;
}

}  // namespace icedem
