#include "app/shielding.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "sim/io/run_output.h"
#include "sim/scene/scene_toml.h"

namespace icedem::app {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
struct Run {
  scene::SceneDesc d;
  std::vector<LoadSample> loads;
};

Run read_run(const fs::path& dir) {
  for (const char* f : {"resolved.toml", "loads.csv"})
    if (!fs::exists(dir / f)) throw scene::SceneError(dir.string() + ": not a finished run (no " + f + ")");
  Run r;
  r.d = scene::load_scene((dir / "resolved.toml").string());
  r.loads = io::read_loads((dir / "loads.csv").string(), r.d.structure.legs);
  if (r.loads.empty()) throw scene::SceneError((dir / "loads.csv").string() + ": no load samples");
  return r;
}

// The horizontal load of an interval: the magnitude of its mean force.
double horizontal(const LegLoad& l) { return std::hypot(l.mean_force.x, l.mean_force.y); }

// Mean horizontal load of leg `k` over samples with t0 <= t < t1, and (`peak`) the largest
// horizontal force of a step among them.
double mean_load(const std::vector<LoadSample>& s, int k, double t0, double t1, double* peak = nullptr) {
  double sum = 0, mx = 0;
  int n = 0;
  for (const auto& x : s)
    if (x.time >= t0 && x.time < t1) {
      const double h = horizontal(x.legs[k]);
      sum += h;
      mx = std::max(mx, x.legs[k].max_horizontal);
      ++n;
    }
  if (peak) *peak = mx;
  return n ? sum / n : 0.0;
}
}  // namespace

int shielding(const std::string& rig_dir, const std::vector<std::string>& refs, double window, double from) {
  const Run rig = read_run(rig_dir);
  std::map<std::string, int> index;
  for (std::size_t k = 0; k < rig.d.structure.legs.size(); ++k)
    index[rig.d.structure.legs[k].name] = static_cast<int>(k);
  json legs = json::array();
  std::vector<std::pair<std::string, Run>> pairs;
  for (const auto& dir : refs) {
    Run ref = read_run(dir);
    if (ref.d.structure.legs.size() != 1)
      throw scene::SceneError(dir + ": a reference run has one leg (made with --only-leg); it has " +
                              std::to_string(ref.d.structure.legs.size()));
    const std::string name = ref.d.structure.legs[0].name;
    if (!index.count(name)) throw scene::SceneError(dir + ": leg '" + name + "' is not a leg of " + rig_dir);
    // A run made with --lead met the same ice time.lead s sooner: put it on the rig's clock.
    for (auto& x : ref.loads) x.time += ref.d.time.lead;
    pairs.emplace_back(name, std::move(ref));
  }
  // The common time range of all runs.
  double t0 = rig.loads.front().time, t1 = rig.loads.back().time;
  for (const auto& [name, ref] : pairs) {
    t0 = std::max(t0, ref.loads.front().time);
    t1 = std::min(t1, ref.loads.back().time);
  }
  t0 = std::max(t0, from);
  if (!(t1 > t0))
    throw scene::SceneError(from > 0 ? "the runs share no time range after --from " + std::to_string(from) + " s"
                                     : "the runs share no time range");
  std::ofstream csv(fs::path(rig_dir) / "shielding.csv");
  csv << "window_end_s";
  for (const auto& [name, ref] : pairs) csv << "," << name << "_rig_N," << name << "_alone_N," << name << "_ratio";
  csv << "\n";
  for (double te = t0 + window; te <= t1 + 1e-9; te += window) {
    csv << te;
    for (const auto& [name, ref] : pairs) {
      const double a = mean_load(rig.loads, index[name], te - window, te), b = mean_load(ref.loads, 0, te - window, te);
      csv << "," << a << "," << b << "," << (b > 0 ? a / b : 0.0);
    }
    csv << "\n";
  }
  std::printf("%-12s %14s %14s %8s %14s %14s %8s  (%.2f to %.2f s)\n", "leg", "rig mean kN", "alone mean kN", "ratio",
              "rig max kN", "alone max kN", "ratio", t0, t1);
  for (const auto& [name, ref] : pairs) {
    double pa = 0, pb = 0;
    const double a = mean_load(rig.loads, index[name], t0, t1 + 1e-9, &pa);
    const double b = mean_load(ref.loads, 0, t0, t1 + 1e-9, &pb);
    legs.push_back({{"leg", name},
                    {"rig_mean_N", a},
                    {"alone_mean_N", b},
                    {"ratio_mean", b > 0 ? a / b : 0.0},
                    {"rig_max_N", pa},
                    {"alone_max_N", pb},
                    {"ratio_max", pb > 0 ? pa / pb : 0.0},
                    {"alone_lead_s", ref.d.time.lead}});
    std::printf("%-12s %14.1f %14.1f %8.3f %14.1f %14.1f %8.3f\n", name.c_str(), a / 1e3, b / 1e3, b > 0 ? a / b : 0.0,
                pa / 1e3, pb / 1e3, pb > 0 ? pa / pb : 0.0);
  }
  json refs_json = json::array();
  for (const auto& r : refs) refs_json.push_back(r);
  const json block = {{"from_s", t0}, {"to_s", t1}, {"window_s", window}, {"references", refs_json}, {"legs", legs}};
  {
    std::ofstream f(fs::path(rig_dir) / "shielding.json");
    f << block.dump(2) << "\n";
  }
  // Add the block to summary.json, replacing the file only once the new one is written.
  const fs::path sp = fs::path(rig_dir) / "summary.json";
  if (fs::exists(sp)) {
    json summary;
    {
      std::ifstream f(sp);
      summary = json::parse(f, nullptr, false);
    }
    if (summary.is_discarded()) throw scene::SceneError(sp.string() + ": not valid JSON; left unchanged");
    summary["shielding"] = block;
    const fs::path tmp = sp.string() + ".tmp";
    {
      std::ofstream f(tmp);
      f << summary.dump(2) << "\n";
      if (!f) throw std::runtime_error("cannot write " + tmp.string());
    }
    fs::rename(tmp, sp);
  }
  return 0;
}

}  // namespace icedem::app
