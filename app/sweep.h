#pragma once
#include <string>
#include <vector>

namespace icedem::app {

struct SweepOptions {
  std::string scene;
  std::vector<std::string> vary;  // "key=v1,v2,..."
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
