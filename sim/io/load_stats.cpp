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
  {
    std::vector<double> sorted(v);
    std::sort(sorted.begin(), sorted.end());
    auto at = [&](double q) {
      const double x = q * static_cast<double>(n - 1);
      const std::size_t lo = static_cast<std::size_t>(x), hi = std::min(lo + 1, n - 1);
      return sorted[lo] + (x - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
    };
    s.p95 = at(0.95);
    s.p99 = at(0.99);
  }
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
  if (best >= static_cast<std::size_t>(kSpectralCycles)) s.period_spectral = n * dt / static_cast<double>(best);

  const std::vector<std::size_t> ev = breaking_events(v, s.mean);
  s.events = static_cast<int>(ev.size());
  if (ev.size() >= 2) {
    std::vector<double> gaps;
    for (std::size_t k = 1; k < ev.size(); ++k) gaps.push_back((ev[k] - ev[k - 1]) * dt);
    std::sort(gaps.begin(), gaps.end());
    auto quantile = [&](double q) {  // linear between order statistics
      const double at = q * (gaps.size() - 1);
      const std::size_t lo = static_cast<std::size_t>(at);
      const std::size_t hi = std::min(lo + 1, gaps.size() - 1);
      return gaps[lo] + (at - lo) * (gaps[hi] - gaps[lo]);
    };
    s.interval_q1 = quantile(0.25);
    s.period_events = quantile(0.5);
    s.interval_q3 = quantile(0.75);
  }
  return s;
}

std::vector<std::size_t> breaking_events(const std::vector<double>& v, double mean) {
  // A candidate is the largest sample since the last event's fall; it becomes an event when
  // the load falls to half of it (and it stands above the mean). A rise that never falls back
  // to half before the record ends is not counted.
  std::vector<std::size_t> at;
  bool have = false;
  std::size_t arg = 0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (!have || v[k] > v[arg]) arg = k, have = true;
    if (v[arg] > mean && v[arg] > 0 && v[k] <= 0.5 * v[arg]) {
      at.push_back(arg);
      have = false;
    }
  }
  return at;
}

}  // namespace icedem::io
