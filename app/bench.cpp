// `icedem bench`: particle-steps per second (particles x steps / wall second) of the
// benchmark sheet and of a scene, the time of each part of the step, the bytes a
// particle-step moves (counted by hand, below) and the fraction of the device's measured
// copy bandwidth that this reaches.
#include "icedem_commit.h"
#include "app/bench.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "sim/backend/device_memory.h"
#include "sim/backend/stepper.h"
#include "app/run.h"
#include "app/video.h"
#include "sim/core/bench_sheet.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

namespace icedem::app {
namespace {

struct Measured {
  std::string label, backend, device, bond_shares;
  int particle_lanes = 1;   // CUDA threads a particle in the force pass
  bool fused_kick = false;  // the kick taken by the force pass (it ran: recomputed shares)
  std::size_t particles = 0, bonds = 0;
  int steps = 0;
  double wall = 0, rate = 0, bytes_per_particle = 0, dt = 0;
  ListStats lists;
  PhaseTimes phases;
  StepTraffic bytes{};   // unique bytes of one particle-step (sim/core/fields.h, rw column)
  double bandwidth = 0;  // measured copy bandwidth of the device, B/s
  std::size_t broken = 0;
};

Measured measure(const std::string& label, Backend b, const HostState& state, const physics::SimParams& params,
                 const StepperOptions& opt, const BenchOptions& o, double bandwidth) {
  Measured m;
  m.label = label;
  auto st = make_stepper(b, state, params, opt);
  st->step(o.warmup);
  st->finish();
  const ListStats lists0 = st->list_stats();
  // Timed: the steps and a wait for the device, not the copy of the state back.
  const auto t0 = std::chrono::steady_clock::now();
  st->step(o.steps);
  st->finish();
  m.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  HostState probe = state;
  st->download(probe);
  m.particles = state.size();
  m.bonds = state.bonds.size();
  m.steps = o.steps;
  m.rate = static_cast<double>(m.particles) * o.steps / m.wall;
  m.bytes_per_particle = static_cast<double>(st->device_bytes()) / m.particles;
  m.backend = backend_name(st->backend());
  m.device = st->device_name();
  m.dt = params.step.dt;
  m.broken = probe.count_bonds(physics::kBondBroken);
  m.lists = st->list_stats();
  m.lists.rebuilds -= lists0.rebuilds;
  m.lists.timed_rebuilds -= lists0.timed_rebuilds;
  m.lists.rebuild_ms -= lists0.rebuild_ms;
  m.lists.steps = o.steps;
  m.bond_shares = physics::bond_shares_name(st->params().bond_shares);
  m.particle_lanes = st->params().particle_lanes;
  if (params.particle_lanes != 0 && m.particle_lanes != params.particle_lanes)  // the CPU takes no lanes
    m.label += " (ran " + std::to_string(m.particle_lanes) + ")";
  m.bytes =
      step_traffic(static_cast<double>(m.bonds) / m.particles, static_cast<double>(m.lists.list_slots) / m.particles,
                   st->params().bond_shares, st->params().fused_kick);
  m.fused_kick = st->params().fused_kick && st->params().bond_shares == physics::kSharesRecomputed;
  m.bandwidth = bandwidth;
  if (o.phases) m.phases = st->profile(o.phase_steps);
  return m;
}

void print_row(const Measured& m) {
  const double moved = m.bytes.total * m.rate;  // B/s
  std::printf("%-24s %-5s %10zu %10zu %7d %9.3f %9.4f %12.4e %7.0f %7.0f %8.1f %6.1f%%\n", m.label.c_str(),
              m.backend.c_str(), m.particles, m.bonds, m.steps, m.wall, 1e3 * m.wall / m.steps, m.rate,
              m.bytes_per_particle, m.bytes.total, moved / 1e9, 100.0 * moved / m.bandwidth);
}

// The share of the timed steps' wall time that went into their list builds, %.
double build_wall_share(const Measured& m) { return m.wall > 0 ? 100.0 * 1e-3 * m.lists.rebuild_ms / m.wall : 0.0; }

void print_phases(const Measured& m) {
  const PhaseTimes& p = m.phases;
  const double per_build = p.neighbor_build_ms;
  const double build_share = m.lists.steps > 0 ? per_build * m.lists.rebuilds / m.lists.steps : 0.0;
  const double step = 1e3 * m.wall / m.steps;
  std::printf(
      "  %s: ms per step %.4f = kick-drift %.4f + particle step %.4f [bonds %.4f, contacts %.4f, legs %.4f, "
      "water+rest %.4f] + load record %.4f + check/10 %.4f + list build %.3f x %lld/%lld steps = %.4f; render pack "
      "%.4f ms a frame; the timed steps' own builds took %.3f ms each, %.1f%% of their wall\n",
      m.label.c_str(), step, p.kick_drift_ms, p.particle_step_ms, p.bonds_ms, p.contacts_ms, p.structure_ms,
      p.water_kick_ms, p.load_record_ms, p.check_ms / 10, per_build, static_cast<long long>(m.lists.rebuilds),
      static_cast<long long>(m.lists.steps), build_share, p.render_pack_ms,
      m.lists.timed_rebuilds > 0 ? m.lists.rebuild_ms / m.lists.timed_rebuilds : 0.0, build_wall_share(m));
}

std::string json_row(const Measured& m) {
  std::ostringstream j;
  const PhaseTimes& p = m.phases;
  j << "    {\"case\": \"" << m.label << "\", \"backend\": \"" << m.backend << "\", \"device\": \"" << m.device
    << "\", \"bond_shares\": \"" << m.bond_shares << "\", \"particle_lanes\": " << m.particle_lanes
    << ", \"fused_kick\": " << (m.fused_kick ? "true" : "false") << ", \"particles\": " << m.particles
    << ", \"bonds\": " << m.bonds << ", \"steps\": " << m.steps << ", \"wall_s\": " << m.wall
    << ", \"ms_per_step\": " << 1e3 * m.wall / m.steps << ", \"particle_steps_per_s\": " << m.rate
    << ", \"device_bytes_per_particle\": " << m.bytes_per_particle << ", \"dt\": " << m.dt
    << ", \"rebuilds\": " << m.lists.rebuilds << ", \"rebuild_ms_in_timed_steps\": " << m.lists.rebuild_ms
    << ", \"list_slots\": " << m.lists.list_slots << ", \"list_capacity\": " << m.lists.list_capacity
    << ", \"broken_bonds\": " << m.broken << ", \"bytes_per_particle_step\": {\"particles\": " << m.bytes.particles
    << ", \"bonds\": " << m.bytes.bonds << ", \"slots\": " << m.bytes.slots << ", \"total\": " << m.bytes.total
    << "}, \"copy_bandwidth_B_per_s\": " << m.bandwidth
    << ", \"bandwidth_fraction\": " << m.bytes.total * m.rate / m.bandwidth
    << ", \"phases_ms\": {\"kick_drift\": " << p.kick_drift_ms << ", \"particle_step\": " << p.particle_step_ms
    << ", \"bonds\": " << p.bonds_ms << ", \"contacts\": " << p.contacts_ms << ", \"structure\": " << p.structure_ms
    << ", \"water_and_rest\": " << p.water_kick_ms << ", \"load_record\": " << p.load_record_ms
    << ", \"check\": " << p.check_ms << ", \"neighbor_build\": " << p.neighbor_build_ms
    << ", \"render_pack\": " << p.render_pack_ms << "}}";
  return j.str();
}

}  // namespace

int run_bench(const BenchOptions& o) {
  // A run folder is checked before anything is timed, so that a bad one costs nothing.
  CheckpointedRun cr;
  if (!o.skins.empty() && o.run.empty()) {
    std::cerr << "icedem bench: --skin times the state of a run: give --run DIR\n";
    return 2;
  }
  if (!o.run.empty()) {
    const std::string why = load_checkpointed_run(o.run, cr);
    if (!why.empty()) {
      std::cerr << "icedem bench: --run " << o.run << ": " << why << "\n";
      return 2;
    }
  }
  // The bond-share modes to time each case in (--bond-shares), labelled when several.
  struct Mode {
    physics::SimParams params;
    std::string suffix;
  };
  std::vector<physics::BondShares> shares;
  for (const std::string& w : o.bond_shares) {
    if (!physics::bond_shares_from_name(w.c_str(), shares.emplace_back())) {
      std::cerr << "icedem bench: --bond-shares " << w << ": not a mode (auto, gathered or recomputed)\n";
      return 2;
    }
  }
  for (const int w : o.lanes)
    if (!physics::particle_lanes_valid(w)) {
      std::cerr << "icedem bench: --lanes " << w << ": not a width (0 for auto, or a power of two up to "
                << physics::kMaxParticleLanes << ")\n";
      return 2;
    }
  // Each bond-share mode (--bond-shares) with each width (--lanes), labelled when several.
  auto modes = [&](const physics::SimParams& p) {
    std::vector<Mode> by_shares;
    if (shares.empty()) by_shares.push_back({p, ""});
    for (const physics::BondShares s : shares) {
      Mode m{p, std::string(", ") + physics::bond_shares_name(s)};
      m.params.bond_shares = s;
      by_shares.push_back(m);
    }
    std::vector<Mode> by_lanes;
    if (o.lanes.empty()) by_lanes = by_shares;
    for (const Mode& m : by_shares)
      for (const int w : o.lanes) {
        Mode l = m;
        l.params.particle_lanes = w;
        l.suffix += w == 0 ? ", auto lanes" : ", " + std::to_string(w) + (w == 1 ? " lane" : " lanes");
        by_lanes.push_back(l);
      }
    if (o.fused_kick.empty()) return by_lanes;
    std::vector<Mode> out;
    for (const Mode& m : by_lanes)
      for (const std::string& f : o.fused_kick) {
        Mode k = m;
        k.params.fused_kick = f == "on";
        k.suffix += k.params.fused_kick ? ", fused" : ", unfused";
        out.push_back(k);
      }
    return out;
  };
  std::vector<Measured> all;
  std::map<std::string, double> bandwidth;
  std::printf("%-24s %-5s %10s %10s %7s %9s %9s %12s %7s %7s %8s %7s\n", "case", "back", "particles", "bonds", "steps",
              "wall_s", "ms/step", "p-steps/s", "B/part", "B/p-st", "GB/s", "of copy");
  auto bw = [&](Backend b) {
    const std::string k = backend_name(b);
    if (!bandwidth.count(k)) bandwidth[k] = copy_bandwidth(b);
    return bandwidth[k];
  };
  for (const std::string& bname : o.backends) {
    Backend b = parse_backend(bname);
    if (b == Backend::kAuto) b = cuda_available() ? Backend::kCuda : Backend::kCpu;
    for (long long n : o.sizes) {
      BenchSheet sheet = make_bench_sheet(n);
      for (const Mode& m : modes(sheet.params)) {
        all.push_back(
            measure("sheet " + std::to_string(sheet.state.size()) + m.suffix, b, sheet.state, m.params, {}, o, bw(b)));
        print_row(all.back());
      }
    }
  }
  if (!o.scene.empty()) {
    // The scene as it runs (water, drive and legs on), then without its legs: their cost.
    const scene::SceneDesc d = scene::load_scene(o.scene);
    const scene::Simulation sim = scene::build_simulation(d);
    Backend b = parse_backend(o.backends.front());
    if (b == Backend::kAuto) b = cuda_available() ? Backend::kCuda : Backend::kCpu;
    for (const Mode& m : modes(sim.params)) {
      all.push_back(measure(d.name + m.suffix, b, sim.state, m.params, sim.options, o, bw(b)));
      print_row(all.back());
      const double with = all.back().rate;
      StepperOptions bare = sim.options;
      bare.structure = Structure{};
      all.push_back(measure(d.name + " (no legs)" + m.suffix, b, sim.state, m.params, bare, o, bw(b)));
      print_row(all.back());
      std::printf("legs (%zu members) cost %.1f%% of the step (throughput without legs / with = %.3f)%s\n",
                  d.structure.members.size(), 100.0 * (all.back().rate / with - 1.0), all.back().rate / with,
                  m.suffix.c_str());
    }
    if (o.render_width > 0) {
      // A film's frame: pack (interop on CUDA), draw, resolve, overlay and readback, timed to
      // the pixels in the recorder's buffer on the host (RGBA, bottom row first, as the film
      // hands them to the encoder); the encoder (a worker thread in a run) is not in it.
      auto st = make_stepper(b, sim.state, sim.params, sim.options);
      st->step(std::max(1, o.warmup));
      st->finish();
      const std::vector<std::string> ways =
          o.render_spheres.empty() ? std::vector<std::string>{d.render.spheres} : o.render_spheres;
      for (const std::string& way : ways) {
        double plain_ms = 0;
        for (const auto& [samples, cues] : {std::pair{1, false}, {4, true}}) {
          scene::SceneDesc dv = d;
          dv.render.spheres = way;
          dv.render.width = o.render_width;
          dv.render.height = o.render_height;
          dv.render.samples = samples;
          dv.render.depth_cues = cues;
          VideoRecorder rec(dv, sim.state, *st, "", true);
          for (int k = 0; k < 3; ++k) rec.render_film_frame(*st);
          const auto t0 = std::chrono::steady_clock::now();
          for (int k = 0; k < o.render_frames; ++k) rec.render_film_frame(*st);
          const double ms =
              1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / o.render_frames;
          if (samples == 1) plain_ms = ms;
          std::printf("render %dx%d, %d sample(s) a pixel, depth cues %s, spheres %s, %s: %.3f ms a frame%s\n",
                      o.render_width, o.render_height, rec.samples(), cues ? "on" : "off",
                      rec.compute_spheres() ? "by compute" : "as impostors", rec.uses_interop() ? "interop" : "upload",
                      ms,
                      samples == 1 ? "" : (" (" + std::to_string(ms / plain_ms).substr(0, 5) + " x plain)").c_str());
          // Where the time goes, in frames of their own (the timed loop above runs without the
          // queries): the GPU's passes and the host's readback, means over the frames.
          rec.set_timing(true);
          render::FrameTiming sum;
          double wall = 0;
          for (int k = 0; k < o.render_frames; ++k) {
            const auto f0 = std::chrono::steady_clock::now();
            rec.render_film_frame(*st);
            wall += 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - f0).count();
            const render::FrameTiming& t = rec.timing();
            sum.shadow_ms += t.shadow_ms, sum.spheres_ms += t.spheres_ms, sum.bonds_ms += t.bonds_ms;
            sum.scene_ms += t.scene_ms;
            sum.resolve_ms += t.resolve_ms, sum.overlay_ms += t.overlay_ms, sum.readback_ms += t.readback_ms;
            sum.gpu_total_ms += t.gpu_total_ms, sum.read_wait_ms += t.read_wait_ms, sum.copy_ms += t.copy_ms;
          }
          rec.set_timing(false);
          const double n = o.render_frames;
          std::printf(
              "  where (ms a frame, timed frames %.3f): GPU %.3f = shadow %.3f + spheres %.3f + bonds %.3f + "
              "rest of scene %.3f + resolve %.3f + overlay %.3f + readback %.3f; "
              "host: wait for the pixels %.3f, copy out %.3f, pack, issue and the rest %.3f\n",
              wall / n, sum.gpu_total_ms / n, sum.shadow_ms / n, sum.spheres_ms / n, sum.bonds_ms / n, sum.scene_ms / n,
              sum.resolve_ms / n, sum.overlay_ms / n, sum.readback_ms / n, sum.read_wait_ms / n, sum.copy_ms / n,
              (wall - sum.read_wait_ms - sum.copy_ms) / n);
        }
      }
    }
  }
  if (!o.run.empty()) {
    // A state later in a run (broken ice, contacts, rubble), from its checkpoint.
    Backend b = parse_backend(o.backends.front());
    if (b == Backend::kAuto) b = cuda_available() ? Backend::kCuda : Backend::kCpu;
    char label[64];
    std::snprintf(label, sizeof label, "%s at %.1f s", cr.scene.name.c_str(),
                  static_cast<double>(cr.snap.steps) * cr.sim.params.step.dt);
    all.push_back(measure(label, b, cr.sim.state, cr.sim.params, cr.sim.options, o, bw(b)));
    print_row(all.back());
    const std::size_t run_row = all.size() - 1;
    // The same state on a grid fitted to the initial sheet only, without the ice's drift: drifted
    // ice then piles into the clamped cells at the grid's edge.
    physics::SimParams initial_box = cr.sim.params;
    fit_grid(initial_box.grid, scene::build_simulation(cr.scene).state, initial_box.grid.cell,
             cr.scene.numerics.grid_margin, cr.scene.numerics.grid_margin_z);
    if (initial_box.grid.nx != cr.sim.params.grid.nx || initial_box.grid.ny != cr.sim.params.grid.ny ||
        initial_box.grid.nz != cr.sim.params.grid.nz) {
      const double swept = all.back().rate;
      all.push_back(
          measure(std::string(label) + ", initial-box grid", b, cr.sim.state, initial_box, cr.sim.options, o, bw(b)));
      print_row(all.back());
      std::printf(
          "grid over the ice's drift (%d x %d x %d cells) against the initial box only (%d x %d x %d): "
          "throughput ratio %.3f\n",
          cr.sim.params.grid.nx, cr.sim.params.grid.ny, cr.sim.params.grid.nz, initial_box.grid.nx, initial_box.grid.ny,
          initial_box.grid.nz, swept / all.back().rate);
    }
    // The same state with other Verlet skins: a wider skin means fewer list rebuilds but more
    // pairs in the list and larger search cells (the grid is refitted for each).
    for (const double f : o.skins) {
      scene::SceneDesc ds = cr.scene;
      ds.numerics.skin_fraction = f;
      physics::SimParams skinned = cr.sim.params;  // the run's parameters, with the skin and its grid
      const physics::SimParams fitted = scene::build_simulation(ds).params;
      skinned.step.skin = fitted.step.skin;
      skinned.grid = fitted.grid;
      char sl[96];
      std::snprintf(sl, sizeof sl, "%s, skin %.3g D", label, f);
      all.push_back(measure(sl, b, cr.sim.state, skinned, cr.sim.options, o, bw(b)));
      print_row(all.back());
      const Measured& m = all.back();
      std::printf(
          "skin %.3g D (%.4g m, %d x %d x %d cells): %lld rebuilds (%.1f%% of the wall), %.2f list slots a particle; "
          "throughput against the run's skin (%.3g D, %lld rebuilds) %.3f\n",
          f, skinned.step.skin, skinned.grid.nx, skinned.grid.ny, skinned.grid.nz,
          static_cast<long long>(m.lists.rebuilds), build_wall_share(m),
          static_cast<double>(m.lists.list_slots) / m.particles, cr.scene.numerics.skin_fraction,
          static_cast<long long>(all[run_row].lists.rebuilds), m.rate / all[run_row].rate);
    }
  }
  for (const auto& [k, v] : bandwidth) std::printf("copy bandwidth (%s, measured): %.1f GB/s\n", k.c_str(), v / 1e9);
  if (o.phases)
    for (const auto& m : all) print_phases(m);
  if (!o.json.empty()) {
    std::ostringstream json;
    json << "{\n  \"icedem\": \"" << ICEDEM_VERSION << "\",\n  \"commit\": \"" << ICEDEM_COMMIT
         << "\",\n  \"results\": [\n";
    for (std::size_t k = 0; k < all.size(); ++k) json << json_row(all[k]) << (k + 1 < all.size() ? ",\n" : "\n");
    json << "  ]\n}\n";
    std::ofstream f(o.json);
    if (!f || !(f << json.str())) {
      std::cerr << "icedem bench: cannot write " << o.json << "\n";
      return 1;
    }
  }
  return 0;
}

}  // namespace icedem::app
