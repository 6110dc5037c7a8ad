// `icedem run`: what a run decides before it touches the disk (a new run or the continuation
// of one), then a session that steps the scene and acts on the periodic schedule
// (app/run_schedule.h): load records, snapshots, checkpoints, frames, jam counts, timeline
// events and progress, and at the end the summary (app/summary.h).
#include "icedem_commit.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/run.h"
#include "app/run_schedule.h"
#include "app/summary.h"
#include "app/video.h"
#include "sim/backend/device_memory.h"
#include "sim/io/checkpoint.h"
#include "sim/io/floe_sizes.h"
#include "sim/io/jam_output.h"
#include "sim/io/run_folder.h"
#include "sim/io/run_output.h"
#include "sim/io/vtk_writer.h"
#include "sim/scene/keel_settle.h"
#include "sim/scene/scene_toml.h"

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

// What `icedem run` settles before it touches the disk.
struct RunPlan {
  bool resuming = false;
  fs::path out;
  scene::SceneDesc d;
  std::string resolved, scene_path;
  CheckpointedRun cr;
};

// --resume: the folder's scene and checkpoint, and how far to go. Returns "" or the reason.
std::string plan_resume(const RunOptions& o, RunPlan& r) {
  r.resuming = true;
  r.out = o.resume;
  if (!o.sets.empty()) return "--set cannot change a run being resumed (its resolved.toml is fixed)";
  const std::string why = load_checkpointed_run(o.resume, r.cr);
  if (!why.empty()) return "cannot resume: " + why;
  r.d = r.cr.scene;
  const StepClock clock(r.cr.sim.params.step.dt);
  const double at = static_cast<double>(r.cr.snap.steps) * clock.dt();
  std::ostringstream m;
  if (o.duration > 0) {
    if (clock.step_at(o.duration) <= r.cr.snap.steps) {
      m << "cannot resume: " << o.resume << " is already at t = " << at << " s; --duration " << o.duration
        << " must be longer than that";
      return m.str();
    }
    r.d.time.duration = o.duration;
  } else if (r.cr.snap.steps >= clock.step_at(r.d.time.duration)) {
    m << "cannot resume: " << o.resume << " finished its " << r.d.time.duration
      << " s (time.duration); to extend it, give a longer --duration, e.g. --resume " << o.resume << " --duration "
      << 2 * r.d.time.duration;
    return m.str();
  }
  r.resolved = scene::scene_to_toml(r.d);
  r.scene_path = io::marker_scene(r.out, io::FolderKind::kRun);
  if (r.scene_path.empty()) r.scene_path = (r.out / "resolved.toml").string();
  return "";
}

std::string plan_new(const RunOptions& o, RunPlan& r) {
  const std::string why = scene_of_new_run(o, r.d);
  if (!why.empty()) return why;
  r.out = o.out.empty() ? fs::path("out") / r.d.name : fs::path(o.out);
  const std::string refuse = io::why_not_writable(r.out, io::FolderKind::kRun, o.force);
  if (!refuse.empty()) return "--out " + refuse;
  r.resolved = scene::scene_to_toml(r.d);
  r.scene_path = fs::absolute(o.scene).lexically_normal().string();
  return "";
}

// Refuses, before allocating, a scene that does not fit on the GPU ("" when it fits).
std::string gpu_memory_refusal(const RunOptions& o, const RunPlan& r, const scene::Simulation& sim, Backend b) {
  if (!(b == Backend::kCuda || (b == Backend::kAuto && cuda_available()))) return "";
  std::size_t free_b = 0, total_b = 0;
  const double need = double(
      estimate_device_bytes(expected_sizes(sim.state.size(), sim.state.bonds.size(), sim.params, r.d.structure)));
  if (!cuda_memory(free_b, total_b) || need <= 0.95 * free_b) return "";
  std::ostringstream m;
  m << (r.resuming ? o.resume : o.scene) << ": the scene needs about " << need / 1e9 << " GB of GPU memory, "
    << free_b / 1e9 << " GB of " << total_b / 1e9 << " GB are free; reduce the sheet or enlarge particle_diameter";
  return m.str();
}

// One run, from the opening of its folder to its summary.
class RunSession {
 public:
  RunSession(RunPlan& plan, scene::Simulation& sim, std::unique_ptr<Stepper> stepper, std::uint32_t scene_crc)
      : crc_(scene_crc),
        r_(plan),
        d_(plan.d),
        sim_(sim),
        st_(std::move(stepper)),
        p_(st_->params()),
        clock_(p_.step.dt),
        out_(plan.out),
        total_(clock_.step_at(d_.time.duration)),
        done_(st_->list_stats().steps) {}

  int run() {
    open_folder();
    open_outputs();
    const int rc = step_loop();
    if (rc != 0) return rc;
    finish();
    return 0;
  }

 private:
  // The inputs are good and the device holds the run: only now touch the output folder.
  void open_folder() {
    std::vector<std::string> foreign;
    if (!r_.resuming) {
      if (fs::exists(out_)) foreign = io::clear_outputs(out_, io::FolderKind::kRun);
      io::create_folder(out_, io::FolderKind::kRun, r_.scene_path);
    } else {
      // The earlier run's results describe a record that is about to change: they go now and
      // come back, complete, when this run ends.
      for (const char* f : {"summary.json", "loads.png", "floes.csv"}) fs::remove(out_ / f);
    }
    io::write_file_atomic(out_ / "resolved.toml", r_.resolved);  // with the duration this run goes to
    log_ = std::make_unique<Log>(out_ / "log.txt", r_.resuming);
    if (r_.resuming)
      log_->line("resumed at t = ", st_->time(), " s (step ", st_->list_stats().steps, ") from ",
                 (out_ / "checkpoint.bin").string(), ", running to ", d_.time.duration, " s");
    else
      log_->line("icedem ", ICEDEM_VERSION, " (", ICEDEM_COMMIT, ") run of ", r_.scene_path);
    if (!foreign.empty()) {
      std::string list;
      for (const auto& f : foreign) list += (list.empty() ? "" : ", ") + f;
      log_->line("note: --force kept what icedem did not write in ", out_.string(), ": ", list);
    }
    const bool recomputed = st_->params().bond_shares == physics::kSharesRecomputed;
    log_->line("backend ", backend_name(st_->backend()), " on ", st_->device_name(), ", bond shares ",
               physics::bond_shares_name(st_->params().bond_shares),
               st_->backend() == Backend::kCuda
                   ? ", " + std::to_string(st_->params().particle_lanes) + " lanes a particle"
                   : std::string(),
               st_->params().fused_kick && recomputed ? ", the kick fused into the force pass" : "");
    // The default fuses the kick where the shares are recomputed; a scene that asks for both
    // the fused kick and gathered shares is told that the kick keeps its own pass.
    if (st_->params().fused_kick && d_.numerics.bond_shares == physics::kSharesGathered)
      log_->line("note: numerics.fused_kick acts with recomputed bond shares only; with ",
                 physics::bond_shares_name(st_->params().bond_shares),
                 " shares the kick keeps its own pass (set numerics.bond_shares = \"recomputed\" to fuse it)");
    log_->line(sim_.state.size(), " particles, ", sim_.state.bonds.size(), " bonds, ", d_.structure.legs.size(),
               d_.structure.legs.size() == 1 ? " leg" : " legs", ", dt ", p_.step.dt, " s, duration ", d_.time.duration,
               " s");
    log_->line("search grid ", grid_description(sim_));
    if (const RidgeResult& rg = sim_.ridge; rg.keel > 0)
      log_->line("ridge: keel ", rg.keel, " particles in ", rg.keel_blocks, " blocks to ", rg.keel_depth,
                 " m below the waterline (", rg.keel_top_width, " m wide under the consolidated layer, porosity ",
                 rg.keel_porosity, "), consolidated layer +", rg.consolidated, " particles to ",
                 rg.consolidated_draft_bottom, " m, sail ", rg.sail, " particles in ", rg.sail_blocks, " blocks; ",
                 rg.freeze_bonds, " freeze bonds, ", rg.overlap_removed, " particles left out where turned blocks met");
    if (const RidgeSpec& rs = d_.ridge.spec; rs.enabled && rs.freeze_settled && !r_.resuming)
      log_->line("ridge: the ice settled for ", rs.freeze_time,
                 " s (no legs, drive or current), then froze where it lay: ", sim_.ridge.settled_freeze_bonds,
                 " freeze bonds at ", rs.freeze_bond_strength,
                 " of the ice's strength; the run starts at t = 0 from there");
    if (const FloeFieldResult& f = sim_.floes; f.floes > 0)
      log_->line("broken ice: ", f.floes, " floes, concentration ", f.concentration, ", mean floe area ", f.mean_area,
                 " m^2 away from the region's edges, thickness ", f.thickness_mean, " m on average (", f.layers_min,
                 "-", f.layers_max, " layers)");
    for (const auto& w : sim_.warnings) log_->line("warning: ", w);
  }

  void open_outputs() {
    loads_ =
        std::make_unique<io::LoadWriter>((out_ / "loads.csv").string(), d_.structure.legs,
                                         r_.resuming ? st_->time() : -1.0, r_.resuming ? &r_.cr.record.loads : nullptr);
    std::signal(SIGINT, on_stop_signal);
    std::signal(SIGTERM, on_stop_signal);
    last_ckpt_wall_ = std::chrono::steady_clock::now();
    ckpt_.interval = d_.output.checkpoint_interval;
    if (ckpt_.on()) ckpt_.next = clock_.first_due(ckpt_.interval, done_ + 1);  // written after the step
    open_snapshots();
    open_jams();
    open_video();
    while (next_event_ < d_.timeline.size() && clock_.step_at(d_.timeline[next_event_].time) < done_)
      ++next_event_;  // already applied before the checkpoint
  }

  // VTK snapshots k = 0, 1, ... at step_at(k * snapshot_interval); a resumed run keeps those
  // written before its checkpoint (at their own times) and removes later ones.
  void open_snapshots() {
    snaps_.interval = d_.output.snapshot_interval;
    if (!snaps_.on()) return;
    const fs::path vtk = out_ / "vtk";
    pvd_ = std::make_unique<io::PvdWriter>((vtk / "ice.pvd").string(), d_.structure.legs.empty() ? "" : "legs.vtp");
    snap_state_ = sim_.state;
    fs::create_directories(vtk);
    if (!d_.structure.legs.empty()) io::write_mesh_vtp((vtk / "legs.vtp").string(), io::structure_mesh(d_.structure));
    if (!r_.resuming) {
      snapshot();
      return;
    }
    while (snaps_.due(clock_) <= done_ && fs::exists(vtk / snap_name(snaps_.next))) {
      pvd_->add(static_cast<double>(snaps_.due(clock_)) * clock_.dt(), snap_name(snaps_.next));
      ++snaps_.next;
    }
    for (long long k = snaps_.next; fs::exists(vtk / snap_name(k)); ++k) fs::remove(vtk / snap_name(k));
  }
  static std::string snap_name(long long k) {
    char b[32];
    std::snprintf(b, sizeof b, "ice_%06lld.vtp", k);
    return b;
  }
  void snapshot() {
    st_->download(snap_state_);
    io::write_ice_vtp((out_ / "vtk" / snap_name(snaps_.next)).string(), snap_state_, p_.bond, st_->time());
    pvd_->add(st_->time(), snap_name(snaps_.next));
    ++snaps_.next;
  }

  // Jamming counts between the legs every jam_interval (rigs of two legs or more), taken before
  // the step they fall on.
  void open_jams() {
    jams_.interval = d_.structure.legs.size() >= 2 ? d_.output.jam_interval : 0.0;
    zone_ = io::jam_zone(d_.structure);
    if (!jams_.on()) return;
    jam_writer_ =
        std::make_unique<io::JamWriter>((out_ / "jam.csv").string(), p_.particle.mass, r_.resuming ? st_->time() : -1.0,
                                        r_.resuming ? &r_.cr.record.jams : nullptr);
    jams_.next = clock_.first_due(jams_.interval, done_);
  }
  void count_jams() {
    const JamStats js = st_->jam_stats(zone_, 0.25 * p_.particle.radius);
    jam_writer_->write(js);
    if (video_) video_->set_jam(js, p_.particle.mass);
    ++jams_.next;
  }

  // A resumed run records its own part of the film, named by the time it starts from.
  void open_video() {
    if (!d_.render.enabled) return;
    frames_.interval = 1.0 / d_.render.fps;
    std::string part;
    if (r_.resuming) {
      char b[64];
      std::snprintf(b, sizeof b, "video_from_%gs", st_->time());
      part = b;
      frames_.next = clock_.first_due(frames_.interval, done_ + 1);
    }
    first_frame_ = frames_.next;
    video_ = std::make_unique<VideoRecorder>(d_, sim_.state, *st_, out_.string(), true, part);
    if (r_.resuming) video_->add_history(loads_->all());  // the chart covers the whole run
    log_->line("rendering ", d_.render.width, "x", d_.render.height, " at ", d_.render.fps,
               " frames per simulated second, ", video_->samples(), " sample(s) a pixel, spheres ",
               video_->compute_spheres() ? "by compute passes" : "as impostors", ", on ", video_->context_description(),
               " into ", video_->output());
    if (!r_.resuming) frame();
  }
  // Every load sample taken from the stepper goes to loads.csv and, when filming, to the
  // film's chart, whoever takes it (a frame, a checkpoint, the progress line).
  void take_samples() {
    const auto samples = st_->take_load_samples();
    loads_->write(samples);
    if (video_) video_->add_history(samples);
  }
  void frame() {
    take_samples();
    video_->frame(*st_, {});
    ++frames_.next;
  }

  void checkpoint() {
    take_samples();
    io::RunRecord rec{loads_->all(), jam_writer_ ? jam_writer_->all() : std::vector<JamStats>{}};
    // The state is copied off the stepper here; its file is written while the run steps on.
    ckpt_writer_.write((out_ / "checkpoint.bin").string(), st_->snapshot(), crc_, io::encode_record(rec));
    log_->file() << "checkpoint at t = " << st_->time() << " s" << std::endl;
    last_ckpt_wall_ = std::chrono::steady_clock::now();
  }

  void apply_timeline() {
    while (next_event_ < d_.timeline.size() && clock_.step_at(d_.timeline[next_event_].time) <= done_) {
      const auto& e = d_.timeline[next_event_++];
      if (e.set_drive) st_->set_drive_velocity(scene::drive_vector(e.drive_speed, e.drive_direction_deg));
      if (e.set_current) st_->set_current(e.current);
      log_->line("t = ", st_->time(), " s: timeline event ", next_event_);
    }
  }

  // The step the stepping must stop at next: a chunk on, the end, or whatever falls due first.
  long long next_stop() const {
    long long until = std::min(done_ + kChunk, total_);
    if (next_event_ < d_.timeline.size()) until = std::min(until, clock_.step_at(d_.timeline[next_event_].time));
    for (const Periodic* s : {&ckpt_, &frames_, &jams_, &snaps_}) until = std::min(until, s->due(clock_));
    return until;
  }

  int step_loop() {
    tty_ = isatty(STDOUT_FILENO);
    t_start_ = st_->time();
    t0_ = last_print_ = std::chrono::steady_clock::now();
    done0_ = done_;
    broken_ = st_->broken_bonds();
    try {
      while (done_ < total_) {
        if (jams_.is_due(clock_, done_)) count_jams();
        apply_timeline();
        const long long n_now = std::max<long long>(1, next_stop() - done_);
        st_->step(static_cast<int>(n_now));
        done_ += n_now;
        if (snaps_.is_due(clock_, done_)) snapshot();
        if (video_ && frames_.is_due(clock_, done_)) frame();
        const auto now = std::chrono::steady_clock::now();
        if (ckpt_.is_due(clock_, done_)) {
          checkpoint();
          ckpt_.next = clock_.first_due(ckpt_.interval, done_ + 1);
        } else if (d_.output.checkpoint_wall_interval > 0 &&
                   std::chrono::duration<double>(now - last_ckpt_wall_).count() >= d_.output.checkpoint_wall_interval &&
                   done_ < total_) {
          checkpoint();
        }
        if (g_stop) return interrupted();
        if (std::chrono::duration<double>(now - last_print_).count() >= d_.output.progress_interval || done_ == total_)
          progress(now);
      }
    } catch (const SimulationError& e) {
      if (tty_) std::printf("\n");
      log_->file() << "simulation stopped at t = " << st_->time() << " s: " << e.what() << std::endl;
      throw;
    }
    if (tty_) std::printf("\n");
    return 0;
  }

  int interrupted() {
    checkpoint();
    ckpt_writer_.wait();
    if (video_) video_->finish();  // the part recorded so far stays a playable file
    if (tty_) std::printf("\n");
    log_->line("interrupted at t = ", st_->time(), " s; continue with: icedem run --resume ", out_.string());
    return 130;
  }

  void progress(std::chrono::steady_clock::time_point now) {
    take_samples();
    broken_ = st_->broken_bonds();
    const double wall = std::chrono::duration<double>(now - t0_).count();
    const double sps = (done_ - done0_) / wall;
    char line[320];
    // The rate is this command's average so far; the wall time and the list builds (over the
    // whole run) let scripts/rate-plot.sh draw the rate and the builds interval by interval.
    std::snprintf(line, sizeof line,
                  "t = %.3f / %.3f s (%5.1f%%)  %.0f steps/s  %.3g particle-steps/s  ETA %s  broken bonds %zu  "
                  "wall %.3f s  list builds %lld",
                  st_->time(), d_.time.duration, 100.0 * done_ / total_, sps, sps * double(sim_.state.size()),
                  io::format_duration((total_ - done_) / sps).c_str(), broken_, wall,
                  static_cast<long long>(st_->list_stats().rebuilds));
    if (tty_) {
      std::printf("\r%s\033[K", line);
    } else {
      std::printf("%s\n", line);  // a log file or pipe sees each line as it comes
    }
    std::fflush(stdout);
    log_->file() << line << std::endl;
    last_print_ = now;
  }

  void finish() {
    checkpoint();  // the final state: `--resume --duration` extends the run from here
    ckpt_writer_.wait();
    if (video_) {
      video_->finish();
      log_->line("video: ", frames_.next - first_frame_, " frames in ", video_->output());
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double n = static_cast<double>(sim_.state.size());
    const double sample_dt = p_.step.dt * sim_.options.sample_every;
    json summary = summary_head(d_, {r_.scene_path, sim_.state.size(), sim_.state.bonds.size(), p_.step.dt, st_->time(),
                                     sample_dt, loads_->all().size()});
    summary["backend"] = backend_name(st_->backend());
    summary["device"] = st_->device_name();
    summary["broken_bonds"] = broken_;
    summary["steps"] = done_;
    // wall_s and particle_steps_per_s are those of this command; a resumed one says where it began.
    summary["wall_s"] = wall;
    summary["particle_steps_per_s"] = n * (done_ - done0_) / wall;
    if (r_.resuming) summary["resumed_from_s"] = t_start_;
    // Neighbour-list builds over the whole run (steps per build: how fast the fastest particles move).
    const ListStats ls_list = st_->list_stats();
    summary["list_builds"] = ls_list.rebuilds;
    summary["list_builds_per_simulated_s"] = st_->time() > 0 ? double(ls_list.rebuilds) / st_->time() : 0.0;
    summary["list_pairs_last_build"] = ls_list.list_slots;
    // This command's builds and the time they took (device time on CUDA), against its wall time.
    summary["list_builds_this_command"] = ls_list.timed_rebuilds;
    summary["list_build_s"] = 1e-3 * ls_list.rebuild_ms;
    summary["list_build_share_of_wall"] = wall > 0 ? 1e-3 * ls_list.rebuild_ms / wall : 0.0;
    log_->line("list builds: ", ls_list.rebuilds, " over the run (",
               st_->time() > 0 ? double(ls_list.rebuilds) / st_->time() : 0.0, " per simulated s); this command's ",
               ls_list.timed_rebuilds, " took ", 1e-3 * ls_list.rebuild_ms, " s, ",
               wall > 0 ? 100.0 * 1e-3 * ls_list.rebuild_ms / wall : 0.0, "% of its ", wall, " s wall");
    const io::LoadSummary ls = io::summarise(loads_->all(), d_.structure.legs, sample_dt);
    const std::string jam_line = add_load_summary(summary, d_, ls, jam_writer_ ? &jam_writer_->all() : nullptr,
                                                  jams_.interval, zone_, p_.particle.mass);
    if (!jam_line.empty()) log_->line(jam_line);
    summary["floes"] = floes();
    if (const RidgeResult& rg = sim_.ridge; rg.keel > 0)
      summary["ridge"] = {{"keel_particles", rg.keel},
                          {"keel_blocks", rg.keel_blocks},
                          {"keel_depth_m", rg.keel_depth},
                          {"keel_top_width_m", rg.keel_top_width},
                          {"keel_cross_section_m2", rg.keel_volume_per_m},
                          {"keel_porosity", rg.keel_porosity},
                          {"keel_porosity_asked", d_.ridge.spec.porosity},
                          {"consolidated_particles_added", rg.consolidated},
                          {"consolidated_bottom_below_waterline_m", rg.consolidated_draft_bottom},
                          {"sail_particles", rg.sail},
                          {"sail_blocks", rg.sail_blocks},
                          {"block_tilt_deg", d_.ridge.spec.block_tilt_deg},
                          {"block_lattice", d_.ridge.spec.random_block_lattice ? "random" : "aligned"},
                          {"freeze_bonds", rg.freeze_bonds},
                          {"freeze_bond_strength", d_.ridge.spec.freeze_bond_strength},
                          {"freeze", d_.ridge.spec.freeze_settled ? "settled" : "as_built"},
                          {"settled_freeze_bonds", rg.settled_freeze_bonds},
                          {"particles_left_out_by_overlap", rg.overlap_removed}};
    if (const FloeFieldResult& f = sim_.floes; f.floes > 0) {
      const FloeFieldSpec& fs = d_.sheet.floes;
      summary["ice_field"] = {{"floes_at_start", f.floes},
                              {"concentration", f.concentration},
                              {"concentration_asked", fs.concentration},
                              {"mean_floe_area_m2", f.mean_area},
                              {"mean_floe_area_asked_m2", M_PI * fs.mean_diameter * fs.mean_diameter / 4.0},
                              {"gap_from_cell_edge_m", f.gap},
                              {"thickness_mean_m", f.thickness_mean},
                              {"layers_min", f.layers_min},
                              {"layers_max", f.layers_max}};
    }
    summary["physical_sanity"] = sanity();
    if (!sim_.warnings.empty()) summary["warnings"] = sim_.warnings;
    io::write_file_atomic(out_ / "summary.json", summary.dump(2) + "\n");
    const std::string plot =
        io::plot_loads((out_ / "loads.csv").string(), (out_ / "loads.png").string(), d_.structure.legs);
    if (!plot.empty()) log_->line("warning: loads.png not drawn: ", plot);
    log_->line("done: ", done_ - done0_, " steps in ", wall, " s wall, ", n * (done_ - done0_) / wall,
               " particle-steps/s; results in ", out_.string());
    for (const auto& l : ls.legs)
      log_->line(l.name, ": Fx max ", l.fx.max / 1e3, " kN, mean ", l.fx.mean / 1e3, " kN, std ", l.fx.std / 1e3,
                 " kN, breaking events ", l.fx.events, " every ", period_text(l.fx.period_events),
                 " (median; quartiles ", period_text(l.fx.interval_q1), " - ", period_text(l.fx.interval_q3),
                 "), spectral period ", period_text(l.fx.period_spectral));
  }

  // The run's largest particle speed and height above the waterline (docs/scenes.md,
  // "physical_sanity"). Once the drive's ramp has ended no particle should move faster than
  // three times the fastest drive of the scene: said in the log and the summary's warnings.
  json sanity() {
    const Extremes ex = st_->extremes();
    double drive = d_.drive.speed;
    for (const auto& e : d_.timeline)
      if (e.set_drive) drive = std::max(drive, e.drive_speed);
    json j{{"max_particle_speed_m_s", ex.max_speed},
           {"max_particle_speed_after_ramp_m_s", ex.max_speed_after_ramp},
           {"max_height_above_waterline_m", ex.max_height},
           {"drive_speed_m_s", drive},
           {"after_ramp_over_drive", drive > 0 ? json(ex.max_speed_after_ramp / drive) : json(nullptr)}};
    if (drive > 0 && ex.max_speed_after_ramp > 3.0 * drive) {
      const std::string w = "a particle moved at " + std::to_string(ex.max_speed_after_ramp) +
                            " m/s after the drive's ramp, more than three times the drive speed (" +
                            std::to_string(drive) + " m/s)";
      log_->line("warning: ", w);
      sim_.warnings.push_back(w);
    }
    log_->line("largest particle speed ", ex.max_speed, " m/s (", ex.max_speed_after_ramp,
               " m/s after the ramp), highest particle centre ", ex.max_height, " m above the waterline");
    // Where the fastest particle was when its check reached the host, for the cause.
    const FastestParticle& f = ex.fastest;
    if (f.particle >= 0) {
      const NearestLeg nl = nearest_leg(d_.structure, f.x);
      const double height = f.x.z - p_.water.level;
      j["fastest_after_ramp"] = {{"particle", f.particle},
                                 {"time_s", f.time},
                                 {"position_m", {f.x.x, f.x.y, f.x.z}},
                                 {"height_above_waterline_m", height},
                                 {"velocity_m_s", {f.v.x, f.v.y, f.v.z}},
                                 {"crushed_depth_m", f.crushed_depth},
                                 {"bonds", f.bonds},
                                 {"intact_bonds", f.intact_bonds},
                                 {"nearest_leg", nl.leg >= 0 ? json(d_.structure.legs[nl.leg].name) : json(nullptr)},
                                 {"distance_to_nearest_leg_m", nl.leg >= 0 ? json(nl.distance) : json(nullptr)}};
      log_->line("fastest particle after the ramp: ", f.particle, " at t = ", f.time, " s, ", height,
                 " m from the waterline",
                 nl.leg >= 0 ? ", " + std::to_string(nl.distance) + " m from " + d_.structure.legs[nl.leg].name : "",
                 ", velocity (", f.v.x, ", ", f.v.y, ", ", f.v.z, ") m/s, crushed ", f.crushed_depth, " m, ",
                 f.intact_bonds, " of its ", f.bonds, " bonds intact");
    } else {
      j["fastest_after_ramp"] = nullptr;
    }
    return j;
  }

  // The floes of the final state (floes.csv, the summary's block): their extent along the
  // drift is the breaking length.
  json floes() {
    HostState final_state = sim_.state;
    st_->download(final_state);
    const physics::Vec3 drift = physics::norm(p_.step.drive_velocity) > 0 ? p_.step.drive_velocity : p_.water.current;
    const double D = d_.sheet.spec.diameter, h = d_.sheet.spec.thickness;
    long long parent = 0;
    const auto floes =
        io::measure_floes(st_->floe_labels(), final_state, p_.particle.mass, D, sim_.layout.layers, drift, &parent);
    const io::FloeSummary f = io::summarise_floes(floes, io::floe_min_particles(D, h, sim_.layout.layers), parent);
    const std::string why = io::write_floes_csv((out_ / "floes.csv").string(), floes);
    if (!why.empty()) log_->line("warning: ", why);
    char line[256];
    std::snprintf(line, sizeof line,
                  "floes at %.2f s: %d of at least %d particles (%d rubble pieces); along the drift mean %.3g m, "
                  "median %.3g m (%.2g h)",
                  st_->time(), f.floes, f.min_particles, f.rubble_pieces, f.along_mean, f.along_median,
                  f.along_mean / h);
    log_->line(line);
    return floes_json(f, st_->time(), h, std::hypot(drift.x, drift.y));
  }

  static constexpr long long kChunk = 200;
  std::uint32_t crc_;  // the scene's checksum, carried by every checkpoint
  RunPlan& r_;
  const scene::SceneDesc& d_;
  scene::Simulation& sim_;
  std::unique_ptr<Stepper> st_;
  const physics::SimParams& p_;
  StepClock clock_;
  fs::path out_;
  long long total_, done_, done0_ = 0, first_frame_ = 0;
  std::unique_ptr<Log> log_;
  std::unique_ptr<io::LoadWriter> loads_;
  std::unique_ptr<io::PvdWriter> pvd_;
  std::unique_ptr<io::JamWriter> jam_writer_;
  std::unique_ptr<VideoRecorder> video_;
  HostState snap_state_;  // sized like the state only when snapshots are written
  std::vector<std::pair<double, double>> zone_;
  Periodic ckpt_, snaps_, jams_, frames_;
  io::CheckpointWriter ckpt_writer_;
  std::size_t next_event_ = 0, broken_ = 0;
  bool tty_ = false;
  double t_start_ = 0;
  std::chrono::steady_clock::time_point t0_, last_print_, last_ckpt_wall_;
};

}  // namespace

int run_scene(const RunOptions& o) {
  RunPlan plan;
  const std::string why = o.resume.empty() ? plan_new(o, plan) : plan_resume(o, plan);
  if (!why.empty()) {
    std::cerr << "icedem: " << why << "\n";
    return 2;
  }
  const std::uint32_t crc = scene_checksum(plan.d);
  scene::Simulation sim = plan.resuming ? std::move(plan.cr.sim) : scene::build_simulation(plan.d);
  if (plan.resuming) sim.options.resume = &plan.cr.snap;
  const Backend backend = parse_backend(o.backend);
  if (const std::string no = gpu_memory_refusal(o, plan, sim, backend); !no.empty()) {
    std::cerr << "icedem: " << no << "\n";
    return 2;
  }
  if (!plan.resuming && plan.d.ridge.spec.enabled && plan.d.ridge.spec.freeze_settled) {
    // Before the folder is touched: a keel that cannot settle leaves the earlier results as they are.
    const bool tty = isatty(STDOUT_FILENO);
    const auto started = std::chrono::steady_clock::now();
    double last = -1;
    scene::settle_and_freeze_keel(sim, plan.d, backend, [&](double t, double t_end) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      if (wall - last < 2.0 && t < t_end) return;
      last = wall;
      std::printf("%ssettling the keel before it freezes: t = %.3f / %.3f s, ETA %s%s", tty ? "\r" : "", t, t_end,
                  io::format_duration(t > 0 ? wall * (t_end - t) / t : 0.0).c_str(), tty ? "\033[K" : "\n");
      std::fflush(stdout);
    });
    if (tty) std::printf("\n");
  }
  RunSession session(plan, sim, make_stepper(backend, sim.state, sim.params, sim.options), crc);
  return session.run();
}

}  // namespace icedem::app
