// `icedem sweep`: every combination of the varied keys in a numbered subfolder, and
// sweep.csv with one row of summary statistics per run.
#include "app/sweep.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/run.h"
#include "sim/scene/scene_toml.h"

namespace icedem::app {

namespace fs = std::filesystem;

namespace {
struct Axis {
  std::string key;
  std::vector<std::string> values;
};

std::vector<Axis> parse_axes(const std::vector<std::string>& vary) {
  std::vector<Axis> axes;
  for (const auto& v : vary) {
    const auto eq = v.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == v.size())
      throw scene::SceneError("--vary " + v + ": expected key=v1,v2,... e.g. --vary sheet.thickness=0.3,0.5");
    Axis a{v.substr(0, eq), {}};
    std::stringstream ss(v.substr(eq + 1));
    for (std::string x; std::getline(ss, x, ',');)
      if (!x.empty()) a.values.push_back(x);
    if (a.values.empty()) throw scene::SceneError("--vary " + v + ": no values");
    axes.push_back(a);
  }
  return axes;
}

std::string case_name(std::size_t i) {
  char b[16];
  std::snprintf(b, sizeof b, "%03zu", i);
  return b;
}
}  // namespace

int run_sweep(const SweepOptions& o) {
  const auto axes = parse_axes(o.vary);
  if (axes.empty()) throw scene::SceneError("icedem sweep needs at least one --vary key=v1,v2,...");
  std::size_t total = 1;
  for (const auto& a : axes) total *= a.values.size();
  std::vector<std::vector<std::string>> cases;  // the --set list of each case
  for (std::size_t i = 0; i < total; ++i) {
    // The last axis varies fastest; the sets follow the axes' order (the columns of sweep.csv).
    std::vector<std::size_t> pick(axes.size());
    std::size_t r = i;
    for (std::size_t a = axes.size(); a-- > 0;) {
      pick[a] = r % axes[a].values.size();
      r /= axes[a].values.size();
    }
    std::vector<std::string> sets = o.sets;
    for (std::size_t a = 0; a < axes.size(); ++a) sets.push_back(axes[a].key + "=" + axes[a].values[pick[a]]);
    // Validate every case before running any, so a typo fails at once.
    const scene::SceneDesc d = scene::load_scene(o.scene, sets);
    (void)d;
    cases.push_back(sets);
  }
  const scene::SceneDesc base = scene::load_scene(o.scene, o.sets);
  const fs::path out = o.out.empty() ? fs::path("out") / (base.name + "-sweep") : fs::path(o.out);
  if (!o.collect) {
    if (fs::exists(out) && !fs::is_empty(out) && !o.force) {
      std::cerr << "icedem: " << out.string() << " exists and holds an earlier sweep; use --force to replace it\n";
      return 2;
    }
    fs::create_directories(out);
  }
  if (o.emit_slurm) {
    std::ofstream c(out / "cases.txt");
    for (const auto& sets : cases) {
      for (std::size_t k = o.sets.size(); k < sets.size(); ++k) c << (k > o.sets.size() ? " " : "") << "--set " << sets[k];
      c << "\n";
    }
    std::ofstream s(out / "sweep.slurm");
    s << "#!/bin/bash\n#SBATCH --job-name=" << base.name << "-sweep\n#SBATCH --array=0-" << total - 1
      << "\n#SBATCH --gres=gpu:1\n#SBATCH --output=" << (out / "%a.out").string() << "\n"
      << "# One icedem run per array task; afterwards: icedem sweep " << o.scene << " --vary ... --collect --out "
      << out.string() << "\nset -euo pipefail\n"
      << "case=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" " << (out / "cases.txt").string() << ")\n"
      << "dir=" << out.string() << "/$(printf %03d \"$SLURM_ARRAY_TASK_ID\")\n"
      << "icedem run " << o.scene;
    for (const auto& st : o.sets) s << " --set " << st;
    if (o.duration > 0) s << " --duration " << o.duration;
    s << " --backend " << o.backend << " $case --out \"$dir\" --force\n";
    std::cout << "wrote " << (out / "sweep.slurm").string() << " (" << total << " array tasks) and "
              << (out / "cases.txt").string() << "; submit with: sbatch " << (out / "sweep.slurm").string() << "\n";
    return 0;
  }
  int failures = 0;
  for (std::size_t i = 0; i < total && !o.collect; ++i) {
    RunOptions r;
    r.scene = o.scene;
    r.sets = cases[i];
    r.out = (out / case_name(i)).string();
    r.backend = o.backend;
    r.duration = o.duration;
    r.force = true;
    std::cout << "sweep case " << i + 1 << "/" << total << ":";
    for (std::size_t k = o.sets.size(); k < cases[i].size(); ++k) std::cout << " " << cases[i][k];
    std::cout << "\n";
    const int rc = run_scene(r);
    if (rc != 0) {
      ++failures;
      std::cerr << "icedem: sweep case " << case_name(i) << " failed with exit code " << rc << "\n";
    }
  }
  // sweep.csv: the varied values, then the summary statistics of each run.
  std::ofstream csv(out / "sweep.csv");
  csv << "case";
  for (const auto& a : axes) csv << "," << a.key;
  csv << ",status,particles,broken_bonds,wall_s,particle_steps_per_s,base_shear_max_N,base_shear_mean_N,"
         "overturning_max_Nm";
  for (const auto& l : base.structure.legs)
    csv << "," << l.name << "_Fx_max_N," << l.name << "_Fx_mean_N," << l.name << "_Fx_std_N," << l.name
        << "_Fy_max_N," << l.name << "_Fx_period_s";
  csv << "\n";
  for (std::size_t i = 0; i < total; ++i) {
    csv << case_name(i);
    for (std::size_t k = o.sets.size(); k < cases[i].size(); ++k)
      csv << "," << cases[i][k].substr(cases[i][k].find('=') + 1);
    const fs::path sj = out / case_name(i) / "summary.json";
    std::ifstream f(sj);
    if (!f) {
      csv << ",missing\n";
      continue;
    }
    const nlohmann::json j = nlohmann::json::parse(f);
    csv << ",ok," << j["particles"] << "," << j["broken_bonds"] << "," << j["wall_s"] << "," << j["particle_steps_per_s"]
        << "," << j["base_shear_N"]["max"] << "," << j["base_shear_N"]["mean"] << "," << j["overturning_moment_Nm"]["max"];
    for (const auto& l : j["legs"])
      csv << "," << l["Fx_N"]["max"] << "," << l["Fx_N"]["mean"] << "," << l["Fx_N"]["std"] << "," << l["Fy_N"]["max"]
          << "," << l["Fx_N"]["period_peaks_s"];
    csv << "\n";
  }
  std::cout << "sweep: " << total << " runs, " << failures << " failed; table in " << (out / "sweep.csv").string()
            << "\n";
  return failures ? 1 : 0;
}

}  // namespace icedem::app
