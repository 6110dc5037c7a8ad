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
  const double quiet_below = 0.01 * std::max(std::abs(s.max), std::abs(s.min));
  s.quiet_share =
      static_cast<double>(std::count_if(v.begin(), v.end(), [&](double x) { return std::abs(x) <= quiet_below; })) /
      static_cast<double>(n);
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
  auto peaks = [](const std::vector<double>& y, double mean, double high) {
    std::vector<std::size_t> at;
    bool in = false;
    std::size_t arg = 0;
    for (std::size_t k = 0; k < y.size(); ++k) {
      if (!in && y[k] > high) in = true, arg = k;
      if (in) {
        if (y[k] > y[arg]) arg = k;
        if (y[k] < mean) {
          at.push_back(arg);
          in = false;
        }
      }
    }
    if (in) at.push_back(arg);
    return at;
  };
  const std::vector<std::size_t> at = peaks(v, s.mean, s.mean + s.std);
  s.peaks = static_cast<int>(at.size());
  if (at.size() >= 2) s.period_peaks = (at.back() - at.front()) * dt / (at.size() - 1);

  // Events: peaks of the centred 0.1 s moving average (same mean, its own std).
  const std::size_t half = static_cast<std::size_t>(std::lround(0.05 / dt));
  std::vector<double> avg(n);
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t k = 0; k < n; ++k) prefix[k + 1] = prefix[k] + v[k];
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t lo = k > half ? k - half : 0, hi = std::min(n, k + half + 1);
    avg[k] = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
  }
  double avar = 0;
  for (double y : avg) avar += (y - s.mean) * (y - s.mean);
  const std::vector<std::size_t> ev = peaks(avg, s.mean, s.mean + std::sqrt(avar / n));
  s.events = static_cast<int>(ev.size());
  if (ev.size() >= 2) s.period_events = (ev.back() - ev.front()) * dt / (ev.size() - 1);
  return s;
}

}  // namespace icedem::io
