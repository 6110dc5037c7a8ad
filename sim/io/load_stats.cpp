#include "sim/io/load_stats.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numeric>
#include <unsupported/Eigen/FFT>

namespace icedem::io {

SeriesStats series_stats(const std::vector<double>& v, double dt) {
  SeriesStats s;
  const std::size_t n = v.size();
  if (n == 0) return s;
  s.max = *std::max_element(v.begin(), v.end());
  s.min = *std::min_element(v.begin(), v.end());
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / n;
  double var = 0;
  for (double x : v) var += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(var / n);
  if (n < 8 || s.std == 0.0) return s;

  // Spectral peak of the mean-removed series (Eigen's FFT, kissfft back end).
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) x[k] = v[k] - s.mean;
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spec;
  fft.fwd(spec, x);
  std::size_t best = 0;
  double pbest = 0;
  for (std::size_t k = 1; k <= n / 2; ++k) {  // skip the mean (k = 0)
    const double pw = std::norm(spec[k]);
    if (pw > pbest) pbest = pw, best = k;
  }
  if (best > 0) s.period_spectral = n * dt / static_cast<double>(best);

  // Peaks: the largest sample of each excursion above mean + std; an excursion ends when
  // the load falls back below the mean (hysteresis against noise).
  const double high = s.mean + s.std;
  std::vector<std::size_t> at;
  bool in = false;
  std::size_t arg = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!in && v[k] > high) in = true, arg = k;
    if (in) {
      if (v[k] > v[arg]) arg = k;
      if (v[k] < s.mean) {
        at.push_back(arg);
        in = false;
      }
    }
  }
  if (in) at.push_back(arg);
  s.peaks = static_cast<int>(at.size());
  if (at.size() >= 2) s.period_peaks = (at.back() - at.front()) * dt / (at.size() - 1);
  return s;
}

}  // namespace icedem::io
