// `icedem info`, `icedem validate`, `icedem summary`, and the loading of a checkpointed run.
#include "icedem_commit.h"
#include "app/run.h"

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sim/backend/device_memory.h"
#include "sim/backend/stepper.h"
#include "sim/core/iso19906.h"
#include "sim/core/material.h"
#include "sim/io/checkpoint.h"
#include "sim/io/floe_sizes.h"
#include "sim/io/jam_output.h"
#include "sim/io/run_folder.h"
#include "sim/io/run_output.h"
#include "sim/io/vtk_writer.h"
#include "app/summary.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

namespace icedem::app {

namespace fs = std::filesystem;
using nlohmann::json;

// "673 x 364 x 17 cells of 0.275 m, covering 100% of the ice's 75 m drift" (icedem info, log).
std::string grid_description(const scene::Simulation& sim) {
  const auto& g = sim.params.grid;
  char b[160];
  if (sim.grid_travel_m > 0)
    std::snprintf(b, sizeof b, "%d x %d x %d cells of %.4g m, covering %.0f%% of the ice's %.4g m drift", g.nx, g.ny,
                  g.nz, g.cell, 100.0 * sim.grid_travel_covered, sim.grid_travel_m);
  else
    std::snprintf(b, sizeof b, "%d x %d x %d cells of %.4g m (no drive, current or initial velocity)", g.nx, g.ny, g.nz,
                  g.cell);
  return b;
}

int validate_scene(const std::string& path, const std::vector<std::string>& sets) {
  const scene::SceneDesc d = scene::load_scene(path, sets);
  const scene::Simulation sim = scene::build_simulation(d);
  std::cout << path << ": valid (" << sim.state.size() << " particles, " << sim.state.bonds.size() << " bonds, "
            << d.structure.legs.size() << (d.structure.legs.size() == 1 ? " leg)\n" : " legs)\n");
  return 0;
}

int info_scene(const std::string& path, const std::vector<std::string>& sets) {
  const scene::SceneDesc d = scene::load_scene(path, sets);
  const scene::Simulation sim = scene::build_simulation(d);
  const auto& p = sim.params;
  const double n = static_cast<double>(sim.state.size());
  const double steps = std::ceil(d.time.duration / p.step.dt);
  const double bpp =
      double(estimate_device_bytes(expected_sizes(sim.state.size(), sim.state.bonds.size(), p, d.structure))) / n;
  std::printf("scene           %s (%s)\n", d.name.c_str(), path.c_str());
  std::printf("particles       %.0f (%d layers, D = %g m)\n", n, sim.layout.layers, d.sheet.spec.diameter);
  std::printf("bonds           %zu\n", sim.state.bonds.size());
  std::printf("legs            %zu (%zu members)\n", d.structure.legs.size(), d.structure.members.size());
  std::printf("particle mass   %.4g kg\n", p.particle.mass);
  std::printf("time step       %.4g s (stable limit sqrt(m/k) = %.4g s, safety %.3g)\n", p.step.dt,
              critical_time_step(p), d.numerics.dt_safety);
  std::printf("steps           %.0f for %g s\n", steps, d.time.duration);
  std::printf("draft           %.4g m\n", sim.draft);
  std::printf("search grid     %s\n", grid_description(sim).c_str());
  std::printf("device memory   %.0f bytes/particle, %.3f GB in all\n", bpp, bpp * n / 1e9);
  // Measured throughputs (docs/performance.md): 2-core CPU 3.6e6 particle-steps/s; H100 7.0e8,
  // the average of the 75 s truss run with its video (breaking ice slows the step).
  std::printf("wall time       cpu (2 cores): %s, cuda (H100): %s (estimates from docs/performance.md)\n",
              io::format_duration(n * steps / 3.6e6).c_str(), io::format_duration(n * steps / 7.0e8).c_str());
  return 0;
}

std::string window_name(const SummaryWindow& w) {
  char buf[64];
  if (w.to)
    std::snprintf(buf, sizeof buf, "%g-%gs", w.from.value_or(0.0), *w.to);
  else
    std::snprintf(buf, sizeof buf, "%gs-end", w.from.value_or(0.0));
  return buf;
}

std::string icedem_path() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("icedem") : p.string();
}

namespace {

// Keeps the samples in [from, to]; "" or why the window is refused. A window may end up to one
// sample interval past the last sample (a 30 s run's last sample falls just short of 30 s).
std::string cut_to_window(std::vector<LoadSample>& loads, double from, double to, const std::string& csv) {
  const double record_end = loads.back().time;
  const double tol = (loads.back().time - loads.front().time) / static_cast<double>(loads.size() - 1);
  std::ostringstream m;
  if (!(from >= 0.0) || !(to > from)) {
    m << "--from " << from << " --to " << to << ": the window must have 0 <= from < to";
    return m.str();
  }
  if (to > record_end + tol) {
    m << "--to " << to << " s is past the end of " << csv << " (" << record_end << " s)";
    return m.str();
  }
  std::erase_if(loads, [&](const LoadSample& s) { return s.time < from || s.time > to; });
  if (loads.size() < 2) {
    m << "the window " << from << "-" << to << " s holds fewer than two load samples";
    return m.str();
  }
  return "";
}

}  // namespace

int summarise_run(const std::string& dir, bool force, const SummaryWindow& w) {
  const fs::path out(dir);
  const bool windowed = w.from.has_value() || w.to.has_value();
  // A windowed summary never replaces the run's own summary.json.
  const fs::path target = !windowed           ? out / "summary.json"
                          : !w.output.empty() ? fs::path(w.output)
                                              : out / ("summary-" + window_name(w) + ".json");
  for (const char* f : {"resolved.toml", "loads.csv"})
    if (!fs::exists(out / f)) {
      std::cerr << "icedem summary: " << dir << " holds no run (no " << f << ")\n";
      return 2;
    }
  if (windowed && fs::weakly_canonical(target) == fs::weakly_canonical(out / "summary.json")) {
    std::cerr << "icedem summary: --output: a windowed summary may not replace the run's summary.json\n";
    return 2;
  }
  if (fs::exists(target) && !force) {
    std::cerr << "icedem summary: " << target.string() << " exists; use --force to recompute it\n";
    return 2;
  }
  const scene::SceneDesc d = scene::load_scene((out / "resolved.toml").string());
  const scene::Simulation sim = scene::build_simulation(d);
  auto loads = io::read_loads((out / "loads.csv").string(), d.structure.legs);
  if (loads.size() < 2) {
    std::cerr << "icedem summary: " << (out / "loads.csv").string() << " has fewer than two samples\n";
    return 2;
  }
  const double from = w.from.value_or(0.0), to = w.to.value_or(loads.back().time);
  if (windowed) {
    const std::string why = cut_to_window(loads, from, to, (out / "loads.csv").string());
    if (!why.empty()) {
      std::cerr << "icedem summary: " << why << "\n";
      return 2;
    }
  }
  const double sample_dt = (loads.back().time - loads.front().time) / static_cast<double>(loads.size() - 1);
  const std::string marker = io::marker_scene(out, io::FolderKind::kRun);
  json summary =
      summary_head(d, {marker.empty() ? (out / "resolved.toml").string() : marker, sim.state.size(),
                       sim.state.bonds.size(), sim.params.step.dt, loads.back().time, sample_dt, loads.size()});
  summary["recomputed_from"] = "loads.csv and jam.csv (icedem summary)";
  if (windowed) summary["window_s"] = {from, to};
  const double ji = d.structure.legs.size() >= 2 ? d.output.jam_interval : 0.0;
  std::vector<JamStats> jams;
  const bool have_jams = ji > 0 && fs::exists(out / "jam.csv");
  if (have_jams) jams = io::read_jams((out / "jam.csv").string(), sim.params.particle.mass);
  if (windowed) std::erase_if(jams, [&](const JamStats& j) { return j.time < from || j.time > to; });
  const io::LoadSummary ls = io::summarise(loads, d.structure.legs, sample_dt);
  const std::string jam_line = add_load_summary(summary, d, ls, have_jams ? &jams : nullptr, ji,
                                                io::jam_zone(d.structure), sim.params.particle.mass);
  if (!windowed && fs::exists(out / "summary.json")) {
    // Keep what other commands added (icedem shielding) and what only the run knew (the
    // floes are of the final state: a window's summary leaves them out).
    std::ifstream f(out / "summary.json");
    const json old = json::parse(f, nullptr, false);
    if (!old.is_discarded())
      for (const char* k :
           {"shielding", "backend", "device", "wall_s", "particle_steps_per_s", "broken_bonds", "steps",
            "resumed_from_s", "list_builds", "list_pairs_last_build", "floes", "physical_sanity", "warnings"})
        if (old.contains(k)) summary[k] = old[k];
  }
  const fs::path tmp = target.string() + ".tmp";
  {
    std::ofstream f(tmp);
    f << summary.dump(2) << "\n";
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, target);
  for (const auto& l : ls.legs)
    std::printf("%s: Fx max %.1f kN, mean %.1f kN; Fy max %.1f kN, mean %.1f kN; breaking events every %s\n",
                l.name.c_str(), l.fx.max / 1e3, l.fx.mean / 1e3, l.fy.max / 1e3, l.fy.mean / 1e3,
                period_text(l.fx.period_events).c_str());
  if (!jam_line.empty()) std::printf("%s\n", jam_line.c_str());
  std::printf("wrote %s\n", target.string().c_str());
  if (windowed) return 0;  // loads.png shows the whole record
  const std::string plot = io::plot_loads((out / "loads.csv").string(), (out / "loads.png").string(), d.structure.legs);
  if (plot.empty())
    std::printf("wrote %s\n", (out / "loads.png").string().c_str());
  else
    std::fprintf(stderr, "icedem summary: warning: loads.png not drawn: %s\n", plot.c_str());
  return 0;
}

std::uint32_t scene_checksum(scene::SceneDesc d) {
  d.time.duration = 0;  // --resume --duration may extend a run: its checkpoints stay valid
  return io::crc32_of(scene::scene_to_toml(d));
}

std::string load_checkpointed_run(const std::string& dir, CheckpointedRun& r) {
  const fs::path rt = fs::path(dir) / "resolved.toml", ck = fs::path(dir) / "checkpoint.bin";
  if (!fs::is_directory(dir)) return dir + " is not a run folder";
  if (!fs::exists(rt)) return dir + " holds no run (no resolved.toml)";
  if (!fs::exists(ck))
    return dir +
           " has no checkpoint.bin: the run stopped before its first checkpoint. Checkpoints are written every "
           "output.checkpoint_wall_interval s of wall time (default 600), every output.checkpoint_interval s "
           "of simulated time (default none), at SIGINT or SIGTERM and at the end of the run";
  r.scene = scene::load_scene(rt.string());
  std::ifstream f(rt);
  std::stringstream ss;
  ss << f.rdbuf();
  r.resolved = ss.str();
  r.scene_crc = scene_checksum(r.scene);
  r.sim = scene::build_simulation(r.scene);
  try {
    std::string rec;
    r.snap = io::read_checkpoint(ck.string(), r.scene_crc, &rec);
    r.record = io::decode_record(rec, ck.string());
  } catch (const io::CheckpointError& e) {
    return e.what();
  }
  if (r.snap.state.x.size() != r.sim.state.size())
    return "checkpoint has " + std::to_string(r.snap.state.x.size()) + " particles, the scene " +
           std::to_string(r.sim.state.size());
  // The run's bonds are its scene's, and, where the keel froze where it settled
  // (ridge.freeze = "settled"), those freeze bonds besides: every scene bond must be among
  // them, joining the same particles at the same rest length and strength.
  const std::vector<BondPair>& run_bonds = r.snap.state.bonds;
  if (r.snap.state.bond_state.size() != run_bonds.size()) return "checkpoint's bond states and pairs differ in number";
  const bool freezes = r.scene.ridge.spec.enabled && r.scene.ridge.spec.freeze_settled;
  if (run_bonds.size() != r.sim.state.bonds.size() && !(freezes && run_bonds.size() > r.sim.state.bonds.size()))
    return "checkpoint has " + std::to_string(run_bonds.size()) + " bonds, the scene " +
           std::to_string(r.sim.state.bonds.size());
  {
    std::size_t k = 0;
    for (const BondPair& b : r.sim.state.bonds) {
      while (k < run_bonds.size() && bond_before(run_bonds[k], b)) ++k;
      if (k == run_bonds.size() || run_bonds[k].i != b.i || run_bonds[k].j != b.j || run_bonds[k].rest != b.rest ||
          run_bonds[k].strength != b.strength)
        return "checkpoint's bonds are not the scene's: bond " + std::to_string(b.i) + "-" + std::to_string(b.j) +
               " differs or is missing";
    }
  }
#define ICEDEM_TAKE(name, T, init, use, rw, doc) r.sim.state.name = r.snap.state.name;
  ICEDEM_PARTICLE_FIELDS(ICEDEM_TAKE)
#undef ICEDEM_TAKE
  r.sim.ridge.settled_freeze_bonds = static_cast<int>(run_bonds.size() - r.sim.state.bonds.size());
  r.sim.ridge.freeze_bonds += r.sim.ridge.settled_freeze_bonds;
  r.sim.state.bonds = run_bonds;
  r.sim.state.bond_state = r.snap.state.bond_state;
  r.sim.options.resume = &r.snap;
  return "";
}

}  // namespace icedem::app
