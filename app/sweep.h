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
};

int run_sweep(const SweepOptions& o);

}  // namespace icedem::app
