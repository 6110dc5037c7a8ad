// `icedem run`, `icedem info`, `icedem validate`.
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
#include "app/video.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

namespace icedem::app {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int) { g_stop = 1; }

class Log {
 public:
  explicit Log(const fs::path& p, bool append = false) : f_(p, append ? std::ios::app : std::ios::trunc) {}
  template <class... A>
  void line(const A&... a) {
    std::ostringstream s;
    (s << ... << a);
    std::cout << s.str() << "\n";
    f_ << s.str() << "\n";
    f_.flush();
  }
  std::ofstream& file() { return f_; }

 private:
  std::ofstream f_;
};

// ISO 19906 reference loads for a leg, for comparison with the DEM (no ride-up rubble).
json iso_json(const scene::SceneDesc& d, const LegSpec& l) {
  const double h = d.sheet.spec.thickness;
  auto crush = [&](double w) {
    return json{{"temperate_CR_1.8MPa_N", iso::crushing(w, h, 1.8e6)},
                {"sub_arctic_CR_2.4MPa_N", iso::crushing(w, h, 2.4e6)},
                {"arctic_CR_2.8MPa_N", iso::crushing(w, h, 2.8e6)}};
  };
  switch (l.type) {
    case LegSpec::Type::kCylinder:
      return {{"method", "crushing, ISO 19906 A.8.2.4.3.3, w = leg diameter"},
              {"crushing", crush(l.cylinder.diameter)}};
    case LegSpec::Type::kTruss:
      return {{"method", "crushing on one chord, ISO 19906 A.8.2.4.3.3 (no shielding between chords)"},
              {"crushing_per_chord", crush(l.truss.chord_diameter)}};
    case LegSpec::Type::kCone: {
      iso::SlopingInput in{};
      in.width = l.cone.waterline_diameter;
      in.thickness = h;
      in.slope_deg = l.cone.slope_deg;
      in.friction = d.structure.friction;
      in.flexural_strength = d.ice.flexural_strength;
      in.youngs_modulus = d.ice.youngs_modulus;
      in.poisson = d.ice.poisson;
      in.water_density = d.water.density;
      in.ice_density = d.ice.density;
      in.rubble_height = 0.0;
      in.porosity = 0.3;
      in.rubble_angle_deg = 40.0;
      in.rubble_friction_deg = 45.0;
      in.ice_ice_friction = d.ice.friction;
      const iso::CroasdaleTerms c = iso::croasdale(in);
      return {{"method", "Croasdale 2D+3D (ISO 19906 A.8.2.4.4) and Ralston, no ride-up rubble (h_r = 0)"},
              {"croasdale_N", c.total},
              {"croasdale_breaking_N", c.breaking},
              {"croasdale_turning_N", c.turning},
              {"ralston_N", iso::ralston(in, l.cone.top_diameter)}};
    }
  }
  return {};
}

// A period that the record does not define (fewer than two peaks or events, no spectral
// peak) is null, never 0.
json period(double s) { return s > 0 && std::isfinite(s) ? json(s) : json(nullptr); }

std::string period_text(double s) {
  if (!(s > 0) || !std::isfinite(s)) return "undefined";
  char b[32];
  std::snprintf(b, sizeof b, "%.3g s", s);
  return b;
}

json stats_json(const io::SeriesStats& s) {
  return {{"max", s.max},
          {"min", s.min},
          {"mean", s.mean},
          {"std", s.std},
          {"period_spectral_s", period(s.period_spectral)},
          {"period_peaks_s", period(s.period_peaks)},
          {"breaking_events", s.events},
          {"period_events_s", period(s.period_events)},
          {"peaks", s.peaks},
          {"quiet_share", s.quiet_share}};
}

// Loads (per leg with the ISO 19906 reference, base shear, overturning moment) and, with jam
// counts, the jamming block, added to `summary`; returns the jamming line for the log.
std::string add_load_summary(json& summary, const scene::SceneDesc& d, const io::LoadSummary& ls,
                             const std::vector<JamStats>* jams, double ji,
                             const std::vector<std::pair<double, double>>& zone, double particle_mass) {
  json legs = json::array();
  for (std::size_t k = 0; k < ls.legs.size(); ++k) {
    const auto& l = ls.legs[k];
    legs.push_back({{"name", l.name},
                    {"iso19906", iso_json(d, d.structure.legs[k])},
                    {"Fx_N", stats_json(l.fx)},
                    {"Fy_N", stats_json(l.fy)},
                    {"Fz_N", stats_json(l.fz)},
                    {"Mx_Nm", stats_json(l.mx)},
                    {"My_Nm", stats_json(l.my)},
                    {"Mz_Nm", stats_json(l.mz)},
                    {"F_horizontal_N", stats_json(l.horizontal)}});
  }
  summary["legs"] = legs;
  if (ls.legs.size() >= 2) {
    // The paper's shielding measure within the rig: each leg's max and mean Fx over those of
    // the front leg (the one furthest upstream along the drive direction).
    const double a = d.drive.direction_deg * M_PI / 180.0;
    std::size_t front = 0;
    for (std::size_t k = 1; k < d.structure.legs.size(); ++k) {
      const auto& l = d.structure.legs[k];
      const auto& f = d.structure.legs[front];
      if (l.x * std::cos(a) + l.y * std::sin(a) < f.x * std::cos(a) + f.y * std::sin(a)) front = k;
    }
    json ratios = json::array();
    for (std::size_t k = 0; k < ls.legs.size(); ++k) {
      if (k == front) continue;
      const auto& f = ls.legs[front].fx;
      ratios.push_back({{"leg", ls.legs[k].name},
                        {"max_Fx_over_front", f.max != 0 ? json(ls.legs[k].fx.max / f.max) : json(nullptr)},
                        {"mean_Fx_over_front", f.mean != 0 ? json(ls.legs[k].fx.mean / f.mean) : json(nullptr)}});
    }
    summary["rear_over_front"] = {{"front", ls.legs[front].name}, {"legs", ratios}};
  }
  summary["base_shear_N"] = stats_json(ls.shear);
  summary["overturning_moment_Nm"] = stats_json(ls.moment);
  if (!jams) return "";
  const io::JamSummary js = io::summarise_jams(*jams, particle_mass, ji);
  json zone_json = json::array();
  for (const auto& [x, y] : zone) zone_json.push_back({x, y});
  json events = json::array();
  std::vector<io::JamEvent> ev = js.events;
  std::stable_sort(ev.begin(), ev.end(),
                   [](const auto& a, const auto& b) { return a.end - a.start > b.end - b.start; });
  for (std::size_t k = 0; k < ev.size() && k < 20; ++k)
    events.push_back({{"start_s", ev[k].start},
                      {"end_s", ev[k].end + ji},
                      {"max_floes", ev[k].max_floes},
                      {"max_mass_kg", ev[k].max_mass}});
  summary["jamming"] = {{"interval_s", ji},
                        {"zone_xy_m", zone_json},
                        {"samples", js.samples},
                        {"events", js.events.size()},
                        {"total_duration_s", js.total_duration},
                        {"longest_s", js.longest},
                        {"max_jam_mass_kg", js.max_jam_mass},
                        {"max_jam_floe_kg", js.max_floe_mass},
                        {"zone_ice_mass_kg", {{"max", js.zone_mass_max}, {"mean", js.zone_mass_mean}}},
                        {"zone_broken_ice_mass_kg", {{"max", js.zone_broken_max}, {"mean", js.zone_broken_mean}}},
                        {"longest_events", events}};
  std::ostringstream m;
  m << "jamming: " << js.events.size() << " events (floes on two legs or more), " << js.total_duration
    << " s in all, longest " << js.longest << " s, largest jam " << js.max_jam_mass / 1e3
    << " t; ice between the legs up to " << js.zone_mass_max / 1e3 << " t (broken " << js.zone_broken_max / 1e3
    << " t)";
  return m.str();
}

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

}  // namespace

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
  const double record_end = loads.back().time;
  const double from = w.from.value_or(0.0), to = w.to.value_or(record_end);
  if (windowed) {
    // A window may end up to one sample interval past the last sample (a 30 s run's last
    // sample falls just short of 30 s).
    const double tol = (loads.back().time - loads.front().time) / static_cast<double>(loads.size() - 1);
    if (!(from >= 0.0) || !(to > from)) {
      std::cerr << "icedem summary: --from " << from << " --to " << to << ": the window must have 0 <= from < to\n";
      return 2;
    }
    if (to > record_end + tol) {
      std::cerr << "icedem summary: --to " << to << " s is past the end of " << (out / "loads.csv").string() << " ("
                << record_end << " s)\n";
      return 2;
    }
    std::erase_if(loads, [&](const LoadSample& s) { return s.time < from || s.time > to; });
    if (loads.size() < 2) {
      std::cerr << "icedem summary: the window " << from << "-" << to << " s holds fewer than two load samples\n";
      return 2;
    }
  }
  const double sample_dt = (loads.back().time - loads.front().time) / static_cast<double>(loads.size() - 1);
  json summary = {
      {"icedem", ICEDEM_VERSION},
      {"commit", ICEDEM_COMMIT},
      {"scene", io::marker_scene(out, io::FolderKind::kRun).empty() ? (out / "resolved.toml").string()
                                                                    : io::marker_scene(out, io::FolderKind::kRun)},
      {"name", d.name},
      {"recomputed_from", "loads.csv and jam.csv (icedem summary)"},
      {"particles", sim.state.size()},
      {"bonds", sim.state.bonds.size()},
      {"dt_s", sim.params.step.dt},
      {"simulated_s", loads.back().time},
      {"load_samples", loads.size()},
      {"load_interval_s", sample_dt}};
  if (d.time.lead > 0) summary["lead_s"] = d.time.lead;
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
      for (const char* k : {"shielding", "backend", "device", "wall_s", "particle_steps_per_s", "broken_bonds", "steps",
                            "resumed_from_s", "list_builds", "list_pairs_last_build", "floes"})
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
  if (r.snap.state.bond_state.size() != r.sim.state.bonds.size())
    return "checkpoint has " + std::to_string(r.snap.state.bond_state.size()) + " bonds, the scene " +
           std::to_string(r.sim.state.bonds.size());
#define ICEDEM_TAKE(name, T, init, use, rw, doc) r.sim.state.name = r.snap.state.name;
  ICEDEM_PARTICLE_FIELDS(ICEDEM_TAKE)
#undef ICEDEM_TAKE
  r.sim.state.bond_state = r.snap.state.bond_state;
  r.sim.options.resume = &r.snap;
  return "";
}

namespace {

// The scene of a new run: the file with its overrides, --duration and --only-leg applied.
// Returns "" or the reason (exit 2).
std::string scene_of_new_run(const RunOptions& o, scene::SceneDesc& d) {
  d = scene::load_scene(o.scene, o.sets);
  if (o.duration > 0) d.time.duration = o.duration;
  if (o.only_leg.empty()) return "";
  // The same ice against one of the legs alone: the reference of its shielding ratio.
  Structure alone = d.structure;
  alone.legs.clear();
  alone.members.clear();
  std::string names;
  // --lead: the ice moves at the drive speed, so the ice that meets the leg at t meets it,
  // moved lead x speed upstream, at t - lead; the rig's time is this run's plus time.lead.
  const double step = o.lead * d.drive.speed, dir = d.drive.direction_deg * M_PI / 180.0;
  if (o.lead > 0 && !(d.drive.speed > 0))
    return "--lead: " + o.scene + " has no drive (drive.speed = 0): the ice would not come sooner";
  for (auto l : d.structure.legs) {
    names += (names.empty() ? "" : ", ") + l.name;
    if (l.name != o.only_leg) continue;
    l.x -= step * std::cos(dir);
    l.y -= step * std::sin(dir);
    add_leg(alone, l);
  }
  if (alone.legs.empty())
    return "--only-leg " + o.only_leg + ": " + o.scene + " has no such leg (legs: " + (names.empty() ? "none" : names) +
           ")";
  d.structure = alone;
  d.name += "-" + o.only_leg + "-alone";
  if (o.lead > 0) {
    d.time.lead = o.lead;
    // Timed changes of drive and current come lead s sooner too (those before lead at once).
    for (auto& e : d.timeline) e.time = std::max(0.0, e.time - o.lead);
  }
  return "";
}

}  // namespace

int run_scene(const RunOptions& o) {
  const bool resuming = !o.resume.empty();
  fs::path out;
  scene::SceneDesc d;
  std::string resolved, scene_path;
  CheckpointedRun cr;
  if (resuming) {
    out = o.resume;
    if (!o.sets.empty()) {
      std::cerr << "icedem: --set cannot change a run being resumed (its resolved.toml is fixed)\n";
      return 2;
    }
    const std::string why = load_checkpointed_run(o.resume, cr);
    if (!why.empty()) {
      std::cerr << "icedem: cannot resume: " << why << "\n";
      return 2;
    }
    d = cr.scene;
    const double dt = cr.sim.params.step.dt;
    const double at = static_cast<double>(cr.snap.steps) * dt;
    const long long planned = static_cast<long long>(std::ceil(d.time.duration / dt - 1e-9));
    if (o.duration > 0) {
      if (static_cast<long long>(std::ceil(o.duration / dt - 1e-9)) <= cr.snap.steps) {
        std::cerr << "icedem: cannot resume: " << o.resume << " is already at t = " << at << " s; --duration "
                  << o.duration << " must be longer than that\n";
        return 2;
      }
      d.time.duration = o.duration;
    } else if (cr.snap.steps >= planned) {
      std::cerr << "icedem: cannot resume: " << o.resume << " finished its " << d.time.duration
                << " s (time.duration); to extend it, give a longer --duration, e.g. --resume " << o.resume
                << " --duration " << 2 * d.time.duration << "\n";
      return 2;
    }
    resolved = scene::scene_to_toml(d);
    scene_path = io::marker_scene(out, io::FolderKind::kRun);
    if (scene_path.empty()) scene_path = (out / "resolved.toml").string();
  } else {
    const std::string why = scene_of_new_run(o, d);
    if (!why.empty()) {
      std::cerr << "icedem: " << why << "\n";
      return 2;
    }
    out = o.out.empty() ? fs::path("out") / d.name : fs::path(o.out);
    const std::string refuse = io::why_not_writable(out, io::FolderKind::kRun, o.force);
    if (!refuse.empty()) {
      std::cerr << "icedem: --out " << refuse << "\n";
      return 2;
    }
    resolved = scene::scene_to_toml(d);
    scene_path = fs::absolute(o.scene).lexically_normal().string();
  }
  const std::uint32_t scene_crc = scene_checksum(d);
  scene::Simulation sim = resuming ? std::move(cr.sim) : scene::build_simulation(d);
  if (resuming) sim.options.resume = &cr.snap;
  const Backend backend = parse_backend(o.backend);
  if (backend == Backend::kCuda || (backend == Backend::kAuto && cuda_available())) {
    // Refuse before allocating: a scene that does not fit on the GPU.
    std::size_t free_b = 0, total_b = 0;
    const double need = double(
        estimate_device_bytes(expected_sizes(sim.state.size(), sim.state.bonds.size(), sim.params, d.structure)));
    if (cuda_memory(free_b, total_b) && need > 0.95 * free_b) {
      std::cerr << "icedem: " << (resuming ? o.resume : o.scene) << ": the scene needs about " << need / 1e9
                << " GB of GPU memory, " << free_b / 1e9 << " GB of " << total_b / 1e9
                << " GB are free; reduce the sheet or enlarge particle_diameter\n";
      return 2;
    }
  }
  auto stepper = make_stepper(backend, sim.state, sim.params, sim.options);
  // The inputs are good and the device holds the run: only now touch the output folder.
  std::vector<std::string> foreign;
  if (!resuming) {
    if (fs::exists(out)) foreign = io::clear_outputs(out, io::FolderKind::kRun);
    io::create_folder(out, io::FolderKind::kRun, scene_path);
  } else {
    // The earlier run's results describe a record that is about to change: they go now and
    // come back, complete, when this run ends.
    for (const char* f : {"summary.json", "loads.png", "floes.csv"}) fs::remove(out / f);
  }
  io::write_file_atomic(out / "resolved.toml", resolved);  // with the duration this run goes to
  Log log(out / "log.txt", resuming);
  const auto& p = stepper->params();
  const double dt = p.step.dt;
  const double n = static_cast<double>(sim.state.size());
  if (resuming)
    log.line("resumed at t = ", stepper->time(), " s (step ", stepper->counters().steps, ") from ",
             (out / "checkpoint.bin").string(), ", running to ", d.time.duration, " s");
  else
    log.line("icedem ", ICEDEM_VERSION, " (", ICEDEM_COMMIT, ") run of ", scene_path);
  if (!foreign.empty()) {
    std::string list;
    for (const auto& f : foreign) list += (list.empty() ? "" : ", ") + f;
    log.line("note: --force kept what icedem did not write in ", out.string(), ": ", list);
  }
  log.line("backend ", backend_name(stepper->backend()), " on ", stepper->device_name());
  log.line(sim.state.size(), " particles, ", sim.state.bonds.size(), " bonds, ", d.structure.legs.size(),
           d.structure.legs.size() == 1 ? " leg" : " legs", ", dt ", dt, " s, duration ", d.time.duration, " s");
  log.line("search grid ", grid_description(sim));
  for (const auto& w : sim.warnings) log.line("warning: ", w);

  // Everything periodic happens at whole steps: what is due at time T happens at the first step
  // at or after T, whatever else splits the stepping (checkpoints, frames, signals).
  auto step_at = [dt](double T) { return static_cast<long long>(std::ceil(T / dt - 1e-9)); };
  const long long total = step_at(d.time.duration);
  long long done = stepper->counters().steps;
  // The first index k >= 0 of a series k * interval whose step is at least `from`.
  auto first_due = [&](double interval, long long from) {
    long long k =
        std::max<long long>(0, static_cast<long long>(std::floor(static_cast<double>(from) * dt / interval)) - 1);
    while (step_at(static_cast<double>(k) * interval) < from) ++k;
    return k;
  };

  io::LoadWriter loads((out / "loads.csv").string(), d.structure.legs, resuming ? stepper->time() : -1.0,
                       resuming ? &cr.record.loads : nullptr);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  std::unique_ptr<io::JamWriter> jams;
  auto last_ckpt_wall = std::chrono::steady_clock::now();
  auto checkpoint = [&] {
    loads.write(stepper->take_load_samples());
    io::RunRecord rec{loads.all(), jams ? jams->all() : std::vector<JamStats>{}};
    io::write_checkpoint((out / "checkpoint.bin").string(), stepper->snapshot(), scene_crc, io::encode_record(rec));
    log.file() << "checkpoint at t = " << stepper->time() << " s" << std::endl;
    last_ckpt_wall = std::chrono::steady_clock::now();
  };
  const double ck = d.output.checkpoint_interval;
  const double ck_wall = d.output.checkpoint_wall_interval;
  // Steps after `done` at which the next simulated-time checkpoint falls (written after the step).
  long long next_ckpt = ck > 0 ? first_due(ck, done + 1) : 0;

  // VTK snapshots k = 0, 1, ... at step_at(k * snapshot_interval); a resumed run keeps those
  // written before its checkpoint (at their own times) and removes later ones.
  const double si = d.output.snapshot_interval;
  const fs::path vtk = out / "vtk";
  io::PvdWriter pvd((vtk / "ice.pvd").string(), d.structure.legs.empty() ? "" : "legs.vtp");
  long long next_snap = 0;
  HostState snap_state;  // sized like the state only when snapshots are written
  if (si > 0) snap_state = sim.state;
  auto snap_name = [](long long k) {
    char b[32];
    std::snprintf(b, sizeof b, "ice_%06lld.vtp", k);
    return std::string(b);
  };
  auto snapshot = [&] {
    stepper->download(snap_state);
    io::write_ice_vtp((vtk / snap_name(next_snap)).string(), snap_state, p.bond, stepper->time());
    pvd.add(stepper->time(), snap_name(next_snap));
    ++next_snap;
  };
  if (si > 0) {
    fs::create_directories(vtk);
    if (!d.structure.legs.empty()) io::write_mesh_vtp((vtk / "legs.vtp").string(), io::structure_mesh(d.structure));
    if (resuming) {
      while (step_at(static_cast<double>(next_snap) * si) <= done && fs::exists(vtk / snap_name(next_snap))) {
        pvd.add(static_cast<double>(step_at(static_cast<double>(next_snap) * si)) * dt, snap_name(next_snap));
        ++next_snap;
      }
      for (long long k = next_snap; fs::exists(vtk / snap_name(k)); ++k) fs::remove(vtk / snap_name(k));
    } else {
      snapshot();
    }
  }

  // Jamming counts between the legs every jam_interval (rigs of two legs or more), taken before
  // the step they fall on.
  const double ji = d.structure.legs.size() >= 2 ? d.output.jam_interval : 0.0;
  const auto zone = io::jam_zone(d.structure);
  const double jam_reach = 0.25 * p.particle.radius;
  long long next_jam = 0;
  if (ji > 0) {
    jams = std::make_unique<io::JamWriter>((out / "jam.csv").string(), p.particle.mass,
                                           resuming ? stepper->time() : -1.0, resuming ? &cr.record.jams : nullptr);
    next_jam = first_due(ji, done);
  }
  std::unique_ptr<VideoRecorder> video;
  long long next_frame = 0, first_frame = 0;
  double frame_dt = 0;
  if (d.render.enabled) {
    // A resumed run records its own part, named by the time it starts from.
    std::string part;
    frame_dt = 1.0 / d.render.fps;
    if (resuming) {
      char b[64];
      std::snprintf(b, sizeof b, "video_from_%gs", stepper->time());
      part = b;
      next_frame = first_due(frame_dt, done + 1);
    }
    first_frame = next_frame;
    video = std::make_unique<VideoRecorder>(d, sim.state, *stepper, out.string(), true, part);
    if (resuming) video->add_history(loads.all());  // the chart covers the whole run
    log.line("rendering ", d.render.width, "x", d.render.height, " at ", d.render.fps,
             " frames per simulated second on ", video->context_description(), " into ", video->output());
    if (!resuming) {
      auto s0 = stepper->take_load_samples();
      loads.write(s0);
      video->frame(*stepper, s0);
      ++next_frame;
    }
  }
  const bool tty = isatty(STDOUT_FILENO);
  std::size_t next_event = 0;
  while (next_event < d.timeline.size() && step_at(d.timeline[next_event].time) < done)
    ++next_event;  // already applied before the checkpoint
  const double t_start = stepper->time();
  const auto t0 = std::chrono::steady_clock::now();
  auto last_print = t0;
  const long long done0 = done;
  const long long chunk = 200;
  std::size_t broken = stepper->broken_bonds();
  try {
    while (done < total) {
      if (ji > 0 && done >= step_at(static_cast<double>(next_jam) * ji)) {
        const JamStats js = stepper->jam_stats(zone, jam_reach);
        jams->write(js);
        if (video) video->set_jam(js, p.particle.mass);
        ++next_jam;
      }
      while (next_event < d.timeline.size() && step_at(d.timeline[next_event].time) <= done) {
        const auto& e = d.timeline[next_event++];
        if (e.set_drive) stepper->set_drive_velocity(scene::drive_vector(e.drive_speed, e.drive_direction_deg));
        if (e.set_current) stepper->set_current(e.current);
        log.line("t = ", stepper->time(), " s: timeline event ", next_event);
      }
      long long until = std::min(done + chunk, total);
      if (next_event < d.timeline.size()) until = std::min(until, step_at(d.timeline[next_event].time));
      if (ck > 0) until = std::min(until, step_at(static_cast<double>(next_ckpt) * ck));
      if (video) until = std::min(until, step_at(static_cast<double>(next_frame) * frame_dt));
      if (ji > 0) until = std::min(until, step_at(static_cast<double>(next_jam) * ji));
      if (si > 0) until = std::min(until, step_at(static_cast<double>(next_snap) * si));
      const long long n_now = std::max<long long>(1, until - done);
      stepper->step(static_cast<int>(n_now));
      done += n_now;
      if (si > 0 && done >= step_at(static_cast<double>(next_snap) * si)) snapshot();
      if (video && done >= step_at(static_cast<double>(next_frame) * frame_dt)) {
        auto smp = stepper->take_load_samples();
        loads.write(smp);
        video->frame(*stepper, smp);
        ++next_frame;
      }
      const auto now = std::chrono::steady_clock::now();
      if (ck > 0 && done >= step_at(static_cast<double>(next_ckpt) * ck)) {
        checkpoint();
        next_ckpt = first_due(ck, done + 1);
      } else if (ck_wall > 0 && std::chrono::duration<double>(now - last_ckpt_wall).count() >= ck_wall &&
                 done < total) {
        checkpoint();
      }
      if (g_stop) {
        checkpoint();
        if (video) video->finish();  // the part recorded so far stays a playable file
        if (tty) std::printf("\n");
        log.line("interrupted at t = ", stepper->time(), " s; continue with: icedem run --resume ", out.string());
        return 130;
      }
      const double since = std::chrono::duration<double>(now - last_print).count();
      if (since >= d.output.progress_interval || done == total) {
        loads.write(stepper->take_load_samples());
        broken = stepper->broken_bonds();
        const double wall = std::chrono::duration<double>(now - t0).count();
        const double sps = (done - done0) / wall;
        char line[256];
        std::snprintf(line, sizeof line,
                      "t = %.3f / %.3f s (%5.1f%%)  %.0f steps/s  %.3g particle-steps/s  ETA %s  broken bonds %zu",
                      stepper->time(), d.time.duration, 100.0 * done / total, sps, sps * n,
                      io::format_duration((total - done) / sps).c_str(), broken);
        if (tty) {
          std::printf("\r%s\033[K", line);
          std::fflush(stdout);
        } else {
          std::printf("%s\n", line);
          std::fflush(stdout);  // a log file or pipe sees each line as it comes
        }
        log.file() << line << std::endl;
        last_print = now;
      }
    }
  } catch (const SimulationError& e) {
    if (tty) std::printf("\n");
    log.file() << "simulation stopped at t = " << stepper->time() << " s: " << e.what() << std::endl;
    throw;
  }
  if (tty) std::printf("\n");
  checkpoint();  // the final state: `--resume --duration` extends the run from here
  if (video) {
    video->finish();
    log.line("video: ", next_frame - first_frame, " frames in ", video->output());
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double sample_dt = p.step.dt * sim.options.sample_every;
  json summary = {{"icedem", ICEDEM_VERSION},
                  {"commit", ICEDEM_COMMIT},
                  {"scene", scene_path},
                  {"name", d.name},
                  {"backend", backend_name(stepper->backend())},
                  {"device", stepper->device_name()},
                  {"particles", sim.state.size()},
                  {"bonds", sim.state.bonds.size()},
                  {"broken_bonds", broken},
                  {"steps", done},
                  {"dt_s", p.step.dt},
                  {"simulated_s", stepper->time()},
                  {"wall_s", wall},
                  {"particle_steps_per_s", n * (done - done0) / wall},
                  {"load_samples", loads.all().size()},
                  {"load_interval_s", sample_dt}};
  // wall_s and particle_steps_per_s are those of this command; a resumed one says where it began.
  if (resuming) summary["resumed_from_s"] = t_start;
  if (d.time.lead > 0) summary["lead_s"] = d.time.lead;  // the rig's time = this run's + lead_s
  // Neighbour-list builds over the whole run (steps per build: how fast the fastest particles move).
  const ListStats ls_list = stepper->list_stats();
  summary["list_builds"] = ls_list.rebuilds;
  summary["list_pairs_last_build"] = ls_list.list_slots;
  const io::LoadSummary ls = io::summarise(loads.all(), d.structure.legs, sample_dt);
  const std::string jam_line =
      add_load_summary(summary, d, ls, jams ? &jams->all() : nullptr, ji, zone, p.particle.mass);
  if (!jam_line.empty()) log.line(jam_line);
  {
    // The floes of the final state: their extent along the drift is the breaking length.
    HostState final_state = sim.state;
    stepper->download(final_state);
    const physics::Vec3 drift = physics::norm(p.step.drive_velocity) > 0 ? p.step.drive_velocity : p.water.current;
    const double speed = std::hypot(drift.x, drift.y);
    const double D = d.sheet.spec.diameter, h = d.sheet.spec.thickness;
    long long parent = 0;
    const auto floes =
        io::measure_floes(stepper->floe_labels(), final_state, p.particle.mass, D, sim.layout.layers, drift, &parent);
    const io::FloeSummary fs_ = io::summarise_floes(floes, io::floe_min_particles(D, h, sim.layout.layers), parent);
    json fj = {{"at_s", stepper->time()},
               {"rule",
                "connected pieces of unbroken bonds, less the parent sheet (driven, fixed or edge-spring "
                "particles); pieces of plan area below h^2 are rubble"},
               {"min_particles", fs_.min_particles},
               {"floes", fs_.floes},
               {"rubble_pieces", fs_.rubble_pieces},
               {"rubble_particles", fs_.rubble_particles},
               {"parent_particles", fs_.parent_particles},
               {"along_mean_m", fs_.along_mean},
               {"along_median_m", fs_.along_median},
               {"along_mass_weighted_m", fs_.along_mass_weighted},
               {"across_mean_m", fs_.across_mean},
               {"area_mean_m2", fs_.area_mean},
               {"largest_mass_kg", fs_.largest_mass_kg},
               {"along_mean_over_h", fs_.along_mean / h}};
    if (speed > 0 && fs_.floes > 0) fj["implied_period_s"] = fs_.along_mean / speed;  // T = L / v
    summary["floes"] = fj;
    const std::string why = io::write_floes_csv((out / "floes.csv").string(), floes);
    if (!why.empty()) log.line("warning: ", why);
    char line[256];
    std::snprintf(line, sizeof line,
                  "floes at %.2f s: %d of at least %d particles (%d rubble pieces); along the drift mean %.3g m, "
                  "median %.3g m (%.2g h)",
                  stepper->time(), fs_.floes, fs_.min_particles, fs_.rubble_pieces, fs_.along_mean, fs_.along_median,
                  fs_.along_mean / h);
    log.line(line);
  }
  if (!sim.warnings.empty()) summary["warnings"] = sim.warnings;
  io::write_file_atomic(out / "summary.json", summary.dump(2) + "\n");
  const std::string plot = io::plot_loads((out / "loads.csv").string(), (out / "loads.png").string(), d.structure.legs);
  if (!plot.empty()) log.line("warning: loads.png not drawn: ", plot);
  log.line("done: ", done - done0, " steps in ", wall, " s wall, ", n * (done - done0) / wall,
           " particle-steps/s; results in ", out.string());
  for (const auto& l : ls.legs)
    log.line(l.name, ": Fx max ", l.fx.max / 1e3, " kN, mean ", l.fx.mean / 1e3, " kN, std ", l.fx.std / 1e3,
             " kN, period ", period_text(l.fx.period_events), " (breaking events), ", period_text(l.fx.period_peaks),
             " (peaks), ", period_text(l.fx.period_spectral), " (spectrum)");
  return 0;
}

}  // namespace icedem::app
