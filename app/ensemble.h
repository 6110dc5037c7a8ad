#pragma once
// `icedem run SCENE --members N`: N runs of one scene that differ only by where the ice lattice
// meets the legs (sheet.offset_along and offset_across, drawn uniformly within one period of
// the packing from --seed), each a run folder NNN of the ensemble folder, run as child
// processes (up to `parallel` at once). Then ensemble.json and ensemble.csv: the mean, standard
// deviation, 95% interval of the mean and range of every headline quantity.
#include <string>
#include <vector>

#include "app/run.h"

namespace icedem::app {

struct EnsembleOptions {
  RunOptions run;  // the scene, --set, --backend, --duration, --out, --force of every member
  int members = 0;
  int parallel = 0;  // members at once; 0: as many as the device holds (cpu backend: 1)
  unsigned long long seed = 1;
};

int run_ensemble(const EnsembleOptions& o);

// Rewrites ensemble.json and ensemble.csv of an ensemble folder from its members' summaries
// (`icedem summary ENSEMBLE_DIR`). Returns the exit code.
int collect_ensemble(const std::string& dir);

// The spread of a quantity over the members: sample standard deviation (n - 1), the 95%
// confidence interval of the mean (Student's t with n - 1 degrees of freedom), the range.
struct Spread {
  int n = 0;
  double mean = 0, std = 0, ci_low = 0, ci_high = 0, min = 0, max = 0;
};
Spread spread(const std::vector<double>& values);
// The two-sided 95% quantile of Student's t distribution (t_0.975) for `dof` >= 1.
double student_t975(int dof);

}  // namespace icedem::app
