// Claims: load statistics recover the amplitude, mean, breaking events, their interval
// quartiles and the spectral period of known signals, with noise; no period where the record
// does not define one.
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
  // It falls to 30, below half of its peaks (35), once a period.
  EXPECT_EQ(s.events, 10);
  EXPECT_NEAR(s.period_events, T, 0.01 * T);
}

namespace {
// Ice-breaking loads: the load builds up linearly and drops at failure, with uniform noise of
// +-`noise` of the amplitude on every sample (deterministic generator).
std::vector<double> sawtooth(double dt, int n, double T, double noise, unsigned seed = 1) {
  std::vector<double> v;
  unsigned x = seed;
  for (int k = 0; k < n; ++k) {
    x = x * 1664525u + 1013904223u;
    const double u = (x >> 8) / double(1u << 24) * 2.0 - 1.0;
    v.push_back(124.0 * (std::fmod(k * dt, T) / T + noise * u));
  }
  return v;
}
}  // namespace

TEST(LoadStats, SawtoothBreakingEventsWithNoise) {
  const double dt = 0.005, T = 1.9;
  for (double noise : {0.0, 0.05, 0.1}) {                           // up to +-10% of the peak on every sample
    const auto s = series_stats(sawtooth(dt, 4000, T, noise), dt);  // 10.5 cycles
    EXPECT_NEAR(s.period_events, T, 0.02 * T) << "noise " << noise;
    EXPECT_NEAR(s.interval_q1, T, 0.03 * T) << "noise " << noise;
    EXPECT_NEAR(s.interval_q3, T, 0.03 * T) << "noise " << noise;
    EXPECT_EQ(s.events, 10) << "noise " << noise;
    EXPECT_NEAR(s.period_spectral, T, 0.05 * T) << "noise " << noise;
  }
}

TEST(LoadStats, IntervalQuartilesOfMixedPeriods) {
  // Failures alternately 1.5 s and 2.5 s apart: median 2.0 s, quartiles 1.5 and 2.5 s.
  const double dt = 0.005;
  std::vector<double> v;
  for (int c = 0; c < 9; ++c) {
    const double T = c % 2 ? 2.5 : 1.5;
    for (int k = 0; k < static_cast<int>(std::lround(T / dt)); ++k) v.push_back(100.0 * k * dt / T);
  }
  v.push_back(0.0);
  const auto s = series_stats(v, dt);
  EXPECT_EQ(s.events, 9);
  EXPECT_NEAR(s.period_events, 2.0, 0.01);
  EXPECT_NEAR(s.interval_q1, 1.5, 0.01);
  EXPECT_NEAR(s.interval_q3, 2.5, 0.01);
}

TEST(LoadStats, ConstantHasNoPeriod) {
  const auto s = series_stats(std::vector<double>(100, 3.0), 0.1);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_EQ(s.period_spectral, 0.0);
  EXPECT_EQ(s.period_events, 0.0);
  EXPECT_EQ(s.events, 0);
}

TEST(LoadStats, SpectralPeriodNeedsSeveralCycles) {
  // Two cycles of a sine in the record: no spectral period (not the record length either).
  const double dt = 0.01;
  std::vector<double> two, five;
  for (int k = 0; k < 600; ++k) two.push_back(std::sin(2 * M_PI * k * dt / 3.0));
  for (int k = 0; k < 600; ++k) five.push_back(std::sin(2 * M_PI * k * dt / 1.2));
  EXPECT_EQ(series_stats(two, dt).period_spectral, 0.0);
  EXPECT_NEAR(series_stats(five, dt).period_spectral, 1.2, 0.02);
}

TEST(LoadStats, BurstOnABaseIsOneEventSeparateSpikesAreMany) {
  // Every 2.1 s a 0.4 s burst of impacts every 0.04 s: on a base of 50 (above half of the
  // spikes' 80) the burst is one breaking event; falling to 2 between impacts, each is one.
  const double dt = 0.005, T = 2.1;
  std::vector<double> on_base, apart;
  for (int k = 0; k < 4200; ++k) {
    const double t = std::fmod(k * dt, T);
    const bool spike = t < 0.4 && std::fmod(t, 0.04) < 0.01;
    on_base.push_back(t < 0.4 ? (spike ? 80.0 : 50.0) : 2.0);
    apart.push_back(spike ? 80.0 : 2.0);
  }
  const auto a = series_stats(on_base, dt), b = series_stats(apart, dt);
  EXPECT_EQ(a.events, 10);
  EXPECT_NEAR(a.period_events, T, 0.02 * T);
  EXPECT_EQ(b.events, 100);
  EXPECT_NEAR(b.period_events, 0.04, 0.005);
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

// The front leg is the one the ice reaches first; legs first loaded in the same sample are
// reported as tied (a square rig's two front legs), and a rig never loaded has none.
TEST(FrontLeg, FirstContactWithTies) {
  std::vector<icedem::io::LegSummary> legs(4);
  legs[0].first_load_s = 1.0;
  legs[1].first_load_s = 0.5;
  legs[2].first_load_s = 0.5;
  legs[3].first_load_s = -1;  // never loaded
  const auto f = icedem::io::front_by_first_contact(legs);
  EXPECT_EQ(f.leg, 1);
  ASSERT_EQ(f.tied.size(), 1u);
  EXPECT_EQ(f.tied[0], 2);
  EXPECT_EQ(icedem::io::front_by_first_contact(std::vector<icedem::io::LegSummary>(2)).leg, -1);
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

TEST(LoadStats, HighPercentilesAreOrderStatistics) {
  // A ramp 0..1 in 10001 samples: the 95th and 99th percentiles are 0.95 and 0.99, whatever
  // the order of the samples; one spike of 100 moves the maximum, not the 99th percentile
  // (it is one sample in 10002).
  std::vector<double> v;
  for (int k = 0; k <= 10000; ++k) v.push_back(((k * 7919) % 10001) / 10000.0);
  auto s = series_stats(v, 0.01);
  EXPECT_NEAR(s.p95, 0.95, 1e-12);
  EXPECT_NEAR(s.p99, 0.99, 1e-12);
  v.push_back(100.0);
  s = series_stats(v, 0.01);
  EXPECT_EQ(s.max, 100.0);
  EXPECT_NEAR(s.p99, 0.99, 2e-4);
}
