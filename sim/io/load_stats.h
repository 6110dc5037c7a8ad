#pragma once
// Statistics of a sampled load history: extremes, mean, standard deviation, breaking events
// and the distribution of their intervals, the spectral period where the record holds
// several cycles, and the share of quiet samples.
#include <cstddef>
#include <vector>

namespace icedem::io {

struct SeriesStats {
  double max = 0, min = 0, mean = 0, std = 0;
  // High percentiles of the series (linear between order statistics): the load exceeded
  // 5% and 1% of the time, as design studies quote beside the maximum.
  double p95 = 0, p99 = 0;
  // s, 1 / frequency of the largest peak of the power spectrum, only when the record holds
  // at least kSpectralCycles of it (0: absent).
  double period_spectral = 0;
  // Breaking events: peaks above the record's mean after which the load falls to half of the
  // peak before the next one rises (a prominence rule, no smoothing window). Their intervals:
  // median (the period) and quartiles, s (0: fewer than two events).
  int events = 0;
  double period_events = 0, interval_q1 = 0, interval_q3 = 0;
  // Share of the samples whose magnitude is at most 1% of the largest: the time the structure
  // is (nearly) free of ice. Near 0 when broken ice keeps the face loaded between failures.
  double quiet_share = 0;
};

inline constexpr int kSpectralCycles = 3;

// The sample indices of the breaking events of `values` (the rule above).
std::vector<std::size_t> breaking_events(const std::vector<double>& values, double mean);

// `values` sampled every `dt` seconds.
SeriesStats series_stats(const std::vector<double>& values, double dt);

}  // namespace icedem::io
