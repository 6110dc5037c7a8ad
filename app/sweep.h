#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace icedem::app {

struct SweepOptions {
  std::string scene;
  std::vector<std::string> vary;  // "key=v1,v2,..."
  // "key=v1,v2,...": keys that move with a varied key instead of multiplying the cases (a drift
  // speed with its current, a thickness with its calibrated strength factors): link[i] takes
  // value k wherever vary[link_axis[i]] takes its value k.
  std::vector<std::string> link;
  std::vector<std::size_t> link_axis;
  std::vector<std::string> sets;
  std::string out;  // default out/<scene name>-sweep
  std::string backend = "auto";
  double duration = 0;
  bool force = false;
  bool emit_slurm = false;  // write the job-array script instead of running
  bool collect = false;     // only gather finished runs into sweep.csv
  // A design study (app/study.h): with members >= 2 every case is an ensemble of that many
  // members (parallel at once, lattice offsets drawn from seed), gathered in study.csv,
  // study.json and the load charts instead of sweep.csv.
  int members = 0;
  int parallel = 0;
  unsigned long long seed = 1;
};

int run_sweep(const SweepOptions& o);

}  // namespace icedem::app
