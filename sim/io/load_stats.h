#pragma once
// Statistics of a sampled load history: extremes, mean, standard deviation, and the period
// of load peaks by two methods (spectral peak; mean interval between peaks), breaking events
// and the share of quiet samples.
#include <vector>

namespace icedem::io {

struct SeriesStats {
  double max = 0, min = 0, mean = 0, std = 0;
  double period_spectral = 0;  // s, 1 / frequency of the largest peak of the power spectrum (0: none)
  double period_peaks = 0;     // s, mean interval between peaks above mean + std (0: fewer than 2)
  int peaks = 0;               // number of such peaks
  // Breaking events: the same peaks found in the 0.1 s moving average, where the rapid
  // spikes of one breaking event (particle impacts) merge into one peak.
  double period_events = 0;  // s, mean interval between events (0: fewer than 2)
  int events = 0;
  // Share of the samples whose magnitude is at most 1% of the largest: the time the structure
  // is (nearly) free of ice. Near 0 when broken ice keeps the face loaded between failures.
  double quiet_share = 0;
};

// `values` sampled every `dt` seconds.
SeriesStats series_stats(const std::vector<double>& values, double dt);

}  // namespace icedem::io
