#pragma once
// What a run leaves in its folder: loads.csv, summary.json, loads.png.
#include <fstream>
#include <string>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/io/load_stats.h"

namespace icedem::io {

// Rig totals at one sample: base shear (sum of the legs' horizontal forces) and overturning
// moment (sum of the legs' horizontal moments about the reference point).
struct RigTotals {
  double shear_x, shear_y, shear, moment_x, moment_y, moment;
};
RigTotals rig_totals(const LoadSample& s);

// Streams samples to loads.csv, one row per load interval: time, per leg Fx Fy Fz Mx My Mz at
// the interval's last step (+ displacement for compliant legs), the interval's means, maxima
// and minima of the six and its largest horizontal force; then the rig totals at the step, the
// interval's mean and largest base shear and overturning moment, and its step count. The
// header names each column with its unit.
class LoadWriter {
 public:
  // append_after >= 0: continue an existing file, keeping its rows up to that time (and taking
  // `kept`, the checkpoint's samples, as the numbers of those rows: full precision).
  LoadWriter(const std::string& path, const std::vector<LegSpec>& legs, double append_after = -1,
             const std::vector<LoadSample>* kept = nullptr);
  void write(const std::vector<LoadSample>& samples);
  const std::vector<LoadSample>& all() const { return kept_; }

 private:
  std::ofstream f_;
  std::vector<LegSpec> legs_;
  std::vector<LoadSample> kept_;
};

// Reads the samples of a loads.csv that LoadWriter wrote.
std::vector<LoadSample> read_loads(const std::string& path, const std::vector<LegSpec>& legs);

// A duration for progress lines: "42s", "3m05s" (under 2 h), "2h07m"; rounded to the shown
// unit first, so 179.6 s reads 3m00s. "?" for a negative or non-finite value.
std::string format_duration(double seconds);

// Statistics of the interval means; max and min are those of every step (LegLoad).
struct LegSummary {
  std::string name;
  SeriesStats fx, fy, fz, mx, my, mz, horizontal;
  double first_load_s = -1;  // time of the first sample whose interval loaded the leg (-1: never loaded)
};

// The front leg: the first to be loaded (first contact). `tied` lists the other legs first
// loaded in the same sample; -1 when no leg was loaded.
struct FrontLeg {
  int leg = -1;
  std::vector<int> tied;
};
FrontLeg front_by_first_contact(const std::vector<LegSummary>& legs);
struct LoadSummary {
  std::vector<LegSummary> legs;
  SeriesStats shear, moment;
};
LoadSummary summarise(const std::vector<LoadSample>& samples, const std::vector<LegSpec>& legs, double dt);

// Draws loads.png (per-leg Fx and Fy histories, kN, as the paper's Figs. 14-16) with gnuplot.
// Returns an empty string on success, else the reason it could not.
std::string plot_loads(const std::string& csv, const std::string& png, const std::vector<LegSpec>& legs);

}  // namespace icedem::io
