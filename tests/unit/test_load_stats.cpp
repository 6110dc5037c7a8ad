// Claims: load statistics recover the amplitude, mean and period of known signals.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/io/load_stats.h"
#include "sim/io/run_output.h"

using icedem::io::series_stats;

TEST(LoadStats, SineWithOffset) {
  const double dt = 0.01, T = 2.0;  // 10 whole periods
  std::vector<double> v;
  for (int k = 0; k < 2000; ++k) v.push_back(50.0 + 20.0 * std::sin(2 * M_PI * k * dt / T));
  const auto s = series_stats(v, dt);
  EXPECT_NEAR(s.max, 70.0, 0.01);
  EXPECT_NEAR(s.min, 30.0, 0.01);
  EXPECT_NEAR(s.mean, 50.0, 0.05);
  EXPECT_NEAR(s.std, 20.0 / std::sqrt(2.0), 0.05);
  EXPECT_NEAR(s.period_spectral, T, 0.05 * T);
  EXPECT_NEAR(s.period_peaks, T, 0.02 * T);
}

TEST(LoadStats, SawtoothIceBreakingLoads) {
  // Load builds up linearly and drops at failure every 1.9 s, as ice loads on a cone.
  const double dt = 0.005, T = 1.9;
  std::vector<double> v;
  for (int k = 0; k < 4000; ++k) v.push_back(124.0 * std::fmod(k * dt, T) / T);
  const auto s = series_stats(v, dt);
  EXPECT_NEAR(s.max, 124.0, 0.5);
  EXPECT_NEAR(s.period_peaks, T, 0.01 * T);
  EXPECT_NEAR(s.period_spectral, T, 0.05 * T);
  EXPECT_GE(s.peaks, 9);
}

TEST(LoadStats, ConstantHasNoPeriod) {
  const auto s = series_stats(std::vector<double>(100, 3.0), 0.1);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_EQ(s.period_spectral, 0.0);
  EXPECT_EQ(s.period_peaks, 0.0);
}

TEST(LoadStats, BurstsOfSpikesAreOneBreakingEventEach) {
  // Every 2.1 s a breaking event: 0.4 s of spikes every 0.04 s (particle impacts), then
  // quiet. Single peaks come at the spike spacing; events at the burst spacing.
  const double dt = 0.005, T = 2.1;
  std::vector<double> v;
  for (int k = 0; k < 4200; ++k) {
    const double t = std::fmod(k * dt, T);
    v.push_back(t < 0.4 && std::fmod(t, 0.04) < 0.01 ? 80.0 : 2.0);
  }
  const auto s = series_stats(v, dt);
  EXPECT_LT(s.period_peaks, 0.5) << "spikes are separate peaks";
  EXPECT_NEAR(s.period_events, T, 0.02 * T);
  EXPECT_EQ(s.events, 10);
}

TEST(LoadStats, QuietShareIsTheTimeTheLoadLetsGo) {
  // Ramps to 100 over 1 s, then 1 s of no load, five times: half the samples are quiet (plus
  // the ramp's first 1%). An offset sine never lets go, and an all-zero record is all quiet.
  const double dt = 0.005;
  std::vector<double> cycles, sine;
  for (int k = 0; k < 2000; ++k) {
    const double t = std::fmod(k * dt, 2.0);
    cycles.push_back(t < 1.0 ? 100.0 * t : 0.0);
    sine.push_back(50.0 + 20.0 * std::sin(2 * M_PI * k * dt));
  }
  EXPECT_NEAR(series_stats(cycles, dt).quiet_share, 0.505, 0.003);
  EXPECT_EQ(series_stats(sine, dt).quiet_share, 0.0);
  EXPECT_EQ(series_stats(std::vector<double>(50, 0.0), dt).quiet_share, 1.0);
}

// Progress lines: each unit rounds before it is split, so no "2m60s" (179.6 s) or "1h60m".
TEST(FormatDuration, RoundsBeforeSplittingIntoUnits) {
  EXPECT_EQ(icedem::io::format_duration(42.4), "42s");
  EXPECT_EQ(icedem::io::format_duration(119.6), "2m00s");
  EXPECT_EQ(icedem::io::format_duration(179.6), "3m00s");
  EXPECT_EQ(icedem::io::format_duration(185.0), "3m05s");
  EXPECT_EQ(icedem::io::format_duration(7199.0), "2h00m");
  EXPECT_EQ(icedem::io::format_duration(3 * 3600 + 59 * 60 + 45), "4h00m");
  EXPECT_EQ(icedem::io::format_duration(-1.0), "?");
}
