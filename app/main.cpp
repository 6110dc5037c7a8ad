// The icedem command line.
#include <CLI/CLI.hpp>

#include <cmath>
#include <exception>
#include <filesystem>
#include <iostream>
#include <set>
#include <sstream>

#include "icedem_commit.h"
#include "app/bench.h"
#include "app/calibrate.h"
#include "app/shielding.h"
#include "sim/io/run_folder.h"
#include "app/rerender.h"
#include "app/ensemble.h"
#include "app/run.h"
#include "app/sweep.h"
#include "sim/scene/scene_toml.h"
#include "sim/backend/stepper.h"

namespace {

// Number checks with plain messages ("must be a finite number > 0"), not CLI11's ranges.
CLI::Validator number(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& v) -> std::string {
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (v.empty() || *end) return "'" + v + "' is not a number";
        if (!std::isfinite(x)) return "must be finite (is " + v + ")";
        if (allow_zero ? x < 0 : x <= 0)
          return std::string("must be ") + (allow_zero ? ">= 0" : "> 0") + " (is " + v + ")";
        return "";
      },
      "");
}
CLI::Validator whole(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& v) -> std::string {
        char* end = nullptr;
        const long long x = std::strtoll(v.c_str(), &end, 10);
        if (v.empty() || *end) return "'" + v + "' is not a whole number";
        if (allow_zero ? x < 0 : x <= 0)
          return std::string("must be ") + (allow_zero ? ">= 0" : "> 0") + " (is " + v + ")";
        return "";
      },
      "");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"icedem: GPU discrete-element simulation of level ice on offshore structures"};
  app.set_version_flag("--version", std::string(ICEDEM_VERSION) + " (" + ICEDEM_COMMIT + ")");
  app.require_subcommand(1);
  app.option_defaults()->always_capture_default();
  const CLI::Validator positive = number(false), non_negative = number(true), count = whole(false),
                       count0 = whole(true);

  icedem::app::BenchOptions bench;
  auto* b = app.add_subcommand("bench", "Measure particle-steps per second on a torn two-layer sheet");
  b->add_option("--particles,-n", bench.sizes, "Sheet sizes (particles), one run each")->expected(1, -1);
  b->add_option("--backend", bench.backends, "Backends: auto, cpu, cuda")->expected(1, -1);
  b->add_option("--steps", bench.steps, "Timed steps")->check(count);
  b->add_option("--warmup", bench.warmup, "Untimed steps first")->check(count0);
  b->add_option("--json", bench.json, "Write the results as JSON to this file");
  b->add_option("--scene", bench.scene, "Also time this scene's first steps with and without its legs");
  b->add_option("--run", bench.run, "Also time the state of this run folder's last checkpoint (later, broken ice)");
  b->add_option("--skin", bench.skins,
                "Also time the --run state with each of these Verlet skins (fractions of the diameter, in (0, 1])")
      ->expected(1, -1)
      ->check(CLI::Range(1e-6, 1.0));
  std::string render_size;
  b->add_option("--render", render_size,
                "Also time the frames of --scene at WIDTHxHEIGHT: without and with antialiasing and depth cues");
  b->add_option("--render-frames", bench.render_frames, "Frames timed for each --render variant")->check(count);
  b->add_option("--render-spheres", bench.render_spheres,
                "Time the --render frames with the spheres drawn each of these ways (render.spheres), side by side")
      ->check(CLI::IsMember({"auto", "compute", "raster"}));
  bool no_phases = false;
  b->add_option("--bond-shares", bench.bond_shares,
                "Time each sheet and --scene case in each of these bond-share modes, side by side")
      ->check(CLI::IsMember({"auto", "gathered", "recomputed"}));
  b->add_option("--lanes", bench.lanes,
                "Time each sheet and --scene case with each of these CUDA threads a particle (0: auto; 1, 2, 4, "
                "8, 16 or 32), side by side")
      ->check(CLI::IsMember({0, 1, 2, 4, 8, 16, 32}));
  b->add_option("--fused-kick", bench.fused_kick,
                "Time each sheet and --scene case with the kick fused into the force pass (on) and without "
                "(off), side by side (numerics.fused_kick; it acts with recomputed shares)")
      ->check(CLI::IsMember({"off", "on"}));
  b->add_flag("--no-phases", no_phases, "Skip the timing of the parts of the step");
  b->add_option("--phase-steps", bench.phase_steps, "Steps for each part's timing")->check(count);

  icedem::app::RunOptions run;
  auto* r = app.add_subcommand("run", "Run a scene: loads.csv, summary.json, loads.png, log.txt in the run folder");
  r->add_option("scene", run.scene, "Scene file (TOML); not with --resume");
  r->add_option("--resume", run.resume, "Continue the run in this folder from its last checkpoint");
  r->add_option("--backend", run.backend, "auto, cpu or cuda")->check(CLI::IsMember({"auto", "cpu", "cuda"}));
  r->add_option("--out", run.out, "Run folder (default out/<scene name>)");
  r->add_option("--set", run.sets, "Override a scene key: --set section.key=value")->expected(1)->take_all();
  r->add_option("--duration", run.duration,
                "Simulated seconds (overrides time.duration; with --resume, a longer one extends a run)")
      ->check(positive)
      ->type_name("SECONDS")
      ->default_str("the scene's");
  r->add_flag("--force", run.force, "Replace an earlier run folder of icedem's (never a folder icedem did not make)");
  r->add_option("--only-leg", run.only_leg, "Keep only this leg (one-leg reference for icedem shielding)")
      ->type_name("NAME");
  r->add_option("--lead", run.lead,
                "With --only-leg: move the leg this many seconds of drive upstream (icedem shielding shifts its "
                "times back)")
      ->check(non_negative)
      ->type_name("SECONDS");
  icedem::app::EnsembleOptions ens;
  r->add_option("--members", ens.members,
                "Run an ensemble of this many members (lattice offsets drawn from --seed) into --out (default "
                "out/<scene name>-ensemble): ensemble.json and ensemble.csv with means and 95% intervals")
      ->check(CLI::Range(2, 1000));
  r->add_option("--parallel", ens.parallel,
                "With --members: members at once (default 1: on one GPU members share it by time slices)")
      ->check(CLI::Range(1, 64));
  r->add_option("--seed", ens.seed, "With --members: seed of the members' lattice offsets")->default_val(1);

  std::string info_scene;
  std::vector<std::string> info_sets;
  auto* inf = app.add_subcommand("info", "Particles, bonds, time step, memory and wall-time estimates of a scene");
  inf->add_option("scene", info_scene, "Scene file (TOML)")->required();
  inf->add_option("--set", info_sets, "Override a scene key")->expected(1)->take_all();

  std::vector<std::string> val_scenes;
  std::vector<std::string> val_sets;
  auto* val = app.add_subcommand("validate", "Check scenes without running them");
  val->add_option("scene", val_scenes, "Scene files (TOML)")->required()->expected(1, -1);
  val->add_option("--set", val_sets, "Override a scene key")->expected(1)->take_all();

  icedem::app::SweepOptions sweep;
  auto* sw = app.add_subcommand("sweep", "Run every combination of varied scene keys; one row each in sweep.csv");
  sw->add_option("scene", sweep.scene, "Scene file (TOML)")->required();
  auto* sw_vary =
      sw->add_option("--vary", sweep.vary, "key=v1,v2,... (repeat for more keys)")->expected(1)->take_all()->required();
  auto* sw_link = sw->add_option("--link", sweep.link,
                                 "key=v1,v2,...: moves with the --vary before it, one value for each of its values "
                                 "(repeat for more keys)")
                      ->expected(1)
                      ->take_all();
  sw->add_option("--set", sweep.sets, "Fixed override for every case")->expected(1)->take_all();
  sw->add_option("--out", sweep.out, "Sweep folder (default out/<scene name>-sweep)");
  sw->add_option("--backend", sweep.backend, "auto, cpu or cuda")->check(CLI::IsMember({"auto", "cpu", "cuda"}));
  sw->add_option("--duration", sweep.duration, "Simulated seconds for every case")
      ->check(positive)
      ->type_name("SECONDS")
      ->default_str("the scene's");
  sw->add_flag("--force", sweep.force, "Replace an existing sweep folder");
  sw->add_flag("--emit-slurm", sweep.emit_slurm, "Write a Slurm job-array script (one task a case) instead of running");
  sw->add_flag("--collect", sweep.collect, "Only gather the finished cases into sweep.csv (study.csv with --members)");
  sw->add_option("--members", sweep.members,
                 "A design study: every case an ensemble of this many members; study.csv, study.json and load "
                 "charts (study-*.png) with each case's mean and 95% interval and the ISO 19906 reference")
      ->check(CLI::Range(2, 1000));
  sw->add_option("--parallel", sweep.parallel,
                 "With --members: members at once (default 1: on one GPU members share it by time slices)")
      ->check(CLI::Range(1, 64));
  sw->add_option("--seed", sweep.seed, "With --members: seed of the members' lattice offsets")->default_val(1);

  icedem::app::RerenderOptions rr;
  auto* ren = app.add_subcommand("render", "Re-render a finished run from its VTK snapshots (no simulation)");
  ren->add_option("run_dir", rr.run_dir, "Run folder (with resolved.toml and vtk/)")->required();
  ren->add_option("--camera", rr.camera, "top, oblique, side, leg, follow, path (the scene's keyframes)")
      ->check(CLI::IsMember({"top", "oblique", "side", "leg", "rear_legs", "follow", "path"}));
  ren->add_option("--layout", rr.layout, "single (the camera) or quad (top, oblique, side, rear legs)")
      ->check(CLI::IsMember({"single", "quad"}));
  ren->add_option("--color", rr.color, "bond_state, floe, speed, depth")
      ->check(CLI::IsMember({"bond_state", "floe", "speed", "depth"}));
  ren->add_option("--format", rr.format, "mp4 or png")->check(CLI::IsMember({"mp4", "png"}));
  ren->add_option("--width", rr.width, "Frame width")->check(count)->default_str("the scene's");
  ren->add_option("--height", rr.height, "Frame height")->check(count)->default_str("the scene's");
  ren->add_option("--at", rr.at,
                  "One still (PNG) of the snapshot nearest to T s, or to the peak load of a leg: peak:LEG");
  ren->add_option("--samples", rr.samples, "Multisampling, samples a pixel (1: none)")
      ->check(count)
      ->default_str("the scene's");
  ren->add_flag("--force", rr.force, "Replace an earlier render of the same name (else a new name is taken)");
  ren->add_option("--fps", rr.fps, "Video frame rate")
      ->check(positive)
      ->default_str("one frame per snapshot in real time");

  std::string cal_scene, cal_backend = "cpu", cal_json;
  std::vector<std::string> cal_sets;
  bool cal_force = false, cal_keel = false;
  int cal_specimens = 1;
  std::vector<int> cal_box{8, 4, 4};
  bool cal_round_trip = false, cal_solve_share = false;
  int cal_max_trials = 6;
  auto* cal =
      app.add_subcommand("calibrate", "Virtual bending and compression tests; bond strengths for the scene's targets");
  cal->add_option("scene", cal_scene, "Scene file (TOML)")->required();
  cal->add_option("--set", cal_sets, "Override a scene key")->expected(1)->take_all();
  cal->add_option("--json", cal_json, "Write the calibration (JSON) to this new file");
  cal->add_flag("--force", cal_force, "With --json: replace an earlier calibration file");
  auto* keel_flag =
      cal->add_flag("--keel", cal_keel,
                    "Direct shear of the scene's ridge keel rubble: cohesion and friction angle against its targets");
  cal->add_option("--specimens", cal_specimens, "With --keel: specimens (seeds) to fit, for the spread of c and phi")
      ->check(CLI::Range(1, 100));
  cal->add_option("--box", cal_box, "With --keel: the shear box's length x width x height in blocks")
      ->delimiter('x')
      ->expected(3)
      ->check(CLI::Range(2, 64))
      ->default_str("8x4x4");
  cal->add_flag("--round-trip", cal_round_trip,
                "With --keel: compress each specimen in plane strain and set its peaks beside the Mohr-Coulomb "
                "prediction of the shear fit");
  cal->add_flag("--solve-share", cal_solve_share,
                "With --keel and ridge.freeze = \"settled\": solve the freeze bonds' strength share for the scene's "
                "keel_cohesion");
  cal->add_option("--max-trials", cal_max_trials, "With --solve-share: trials of every specimen at most")
      ->check(CLI::Range(1, 20));
  std::vector<double> cal_normal_kpa;
  cal->add_option("--normal-stresses", cal_normal_kpa,
                  "With --keel: the shear tests' normal stresses in kPa, at least two (default: half, once and twice "
                  "the keel's buoyant overburden)")
      ->delimiter(',')
      ->needs(keel_flag);
  double cal_rate_window = 1.0;
  cal->add_option("--peak-rate-window", cal_rate_window,
                  "With --keel: a factor on the windows of the rates at the peaks (0.05 m of the shear's travel, 1% "
                  "of the compression's strain, either side), for their sensitivity")
      ->check(CLI::Range(0.01, 100.0))
      ->needs(keel_flag);
  double cal_bedding = 0;
  cal->add_option("--bedding-deg", cal_bedding,
                  "With --keel: turn the specimen's lattice layers and blocks about the box's width axis, so that "
                  "they cross the shear plane (90: across it, and along the compression's platen)")
      ->check(CLI::Range(0.0, 90.0))
      ->needs(keel_flag);
  std::string cal_curve;
  cal->add_option(
         "--curve", cal_curve,
         "With --keel: every shear test's readings (travel, stresses, the force on each fixture) into this new "
         "CSV file")
      ->needs(keel_flag);
  cal->add_option("--backend", cal_backend, "cpu (default), cuda or auto")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}));

  std::string sum_dir;
  bool sum_force = false;
  auto* sm = app.add_subcommand("summary", "Recompute a run's summary.json from its loads.csv and jam.csv");
  sm->add_option("run", sum_dir, "Run folder")->required()->check(CLI::ExistingDirectory);
  sm->add_flag("--force", sum_force, "Replace an existing summary.json (or the window's file)");
  icedem::app::SummaryWindow sum_window;
  sm->add_option("--from", sum_window.from, "Statistics from this time on (s); written beside summary.json");
  sm->add_option("--to", sum_window.to, "Statistics up to this time (s)");
  sm->add_option("--output", sum_window.output, "File for a window's summary (default RUN/summary-FROM-TOs.json)");

  std::string sh_rig;
  std::vector<std::string> sh_refs;
  double sh_window = 5.0, sh_from = 0.0;
  auto* sh =
      app.add_subcommand("shielding", "Each leg's load in the rig against the same leg alone (shielding ratios)");
  sh->add_option("rig", sh_rig, "Run folder of the rig")->required()->check(CLI::ExistingDirectory);
  sh->add_option("--reference", sh_refs, "Run folder of one leg alone (icedem run SCENE --only-leg NAME)")
      ->required()
      ->expected(1)
      ->take_all()
      ->check(CLI::ExistingDirectory);
  sh->add_option("--window", sh_window, "Seconds of the moving windows in shielding.csv")->check(positive);
  sh->add_option("--from", sh_from, "Compare from this time on (s, the rig's clock), e.g. after the first impact")
      ->check(non_negative);

  app.footer(
      "Exit codes: 0 ok, 2 bad input (scene, options, files, checkpoint), 3 the simulation stopped (unstable), "
      "130 interrupted (SIGINT or SIGTERM; a checkpoint was written), 1 other failures.");
  // A first word that is no command and no option: name it and list the commands.
  if (argc > 1 && argv[1][0] != '-') {
    std::set<std::string> names;
    std::string list;
    for (const auto* c : app.get_subcommands([](const CLI::App*) { return true; })) {
      names.insert(c->get_name());
      list += (list.empty() ? "" : ", ") + c->get_name();
    }
    if (!names.count(argv[1])) {
      std::cerr << "icedem: unknown command '" << argv[1] << "' (commands: " << list << "; icedem --help)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  bench.phases = !no_phases;
  if (!render_size.empty()) {
    char x = 0;
    std::istringstream in(render_size);
    if (!(in >> bench.render_width >> x >> bench.render_height) || x != 'x' || bench.render_width < 16 ||
        bench.render_height < 16 || bench.render_width % 2 || bench.render_height % 2 || !in.eof()) {
      std::cerr << "icedem bench: --render " << render_size << ": expected WIDTHxHEIGHT, even numbers of 16 or more\n";
      return 2;
    }
    if (bench.scene.empty()) {
      std::cerr << "icedem bench: --render needs --scene (the scene whose frames are timed)\n";
      return 2;
    }
  }
  try {
    if (*b) return icedem::app::run_bench(bench);
    if (*r) {
      if (run.scene.empty() == run.resume.empty()) {
        std::cerr << "icedem run: give either a scene file or --resume RUN_DIR\n";
        return 2;
      }
      if (run.lead > 0 && run.only_leg.empty()) {
        std::cerr << "icedem run: --lead needs --only-leg (it moves that leg upstream)\n";
        return 2;
      }
      if (ens.members > 0) {
        ens.run = run;
        return icedem::app::run_ensemble(ens);
      }
      if (r->count("--parallel") || r->count("--seed")) {
        std::cerr << "icedem run: --parallel and --seed belong to an ensemble (--members N)\n";
        return 2;
      }
      return icedem::app::run_scene(run);
    }
    if (*sw) {
      // Each --link belongs to the --vary before it on the command line.
      std::size_t varied = 0;
      for (const CLI::Option* opt : sw->parse_order()) {
        if (opt == sw_link) {
          if (varied == 0) {
            std::cerr << "icedem sweep: --link " << sweep.link[sweep.link_axis.size()]
                      << ": a --link follows the --vary whose values it moves with\n";
            return 2;
          }
          sweep.link_axis.push_back(varied - 1);
        } else if (opt == sw_vary) {
          ++varied;
        }
      }
      return icedem::app::run_sweep(sweep);
    }
    if (*sm) {
      if (std::filesystem::exists(std::filesystem::path(sum_dir) /
                                  icedem::io::marker_name(icedem::io::FolderKind::kEnsemble)))
        return icedem::app::collect_ensemble(sum_dir);  // an ensemble folder: its tables again
      return icedem::app::summarise_run(sum_dir, sum_force, sum_window);
    }
    if (*sh) return icedem::app::shielding(sh_rig, sh_refs, sh_window, sh_from);
    if (*cal)
      return cal_keel ? icedem::app::calibrate_keel(
                            cal_scene, cal_sets, cal_backend,
                            {cal_json, cal_force, cal_specimens, cal_box, cal_round_trip, cal_solve_share,
                             cal_max_trials, cal_curve, cal_normal_kpa, cal_rate_window, cal_bedding})
                      : icedem::app::calibrate_scene(cal_scene, cal_sets, cal_backend, cal_json, cal_force);
    if (*ren) return icedem::app::rerender(rr);
    if (*inf) return icedem::app::info_scene(info_scene, info_sets);
    if (*val) {
      int rc = 0;
      for (const auto& f : val_scenes) {
        try {
          icedem::app::validate_scene(f, val_sets);
        } catch (const icedem::scene::SceneError& e) {
          std::cerr << "icedem: " << e.what() << "\n";
          rc = 2;
        } catch (const std::invalid_argument& e) {
          std::cerr << "icedem: " << f << ": " << e.what() << "\n";
          rc = 2;
        }
      }
      return rc;
    }
  } catch (const icedem::scene::SceneError& e) {
    std::cerr << "icedem: " << e.what() << "\n";
    return 2;
  } catch (const icedem::SimulationError& e) {
    std::cerr << "icedem: simulation stopped: " << e.what() << "\n";
    return 3;
  } catch (const std::invalid_argument& e) {
    std::cerr << "icedem: " << e.what() << "\n";
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path that cannot be written or read: name it and say why.
    std::cerr << "icedem: " << e.path1().string() << ": " << e.code().message();
    if (!e.path2().empty()) std::cerr << " (" << e.path2().string() << ")";
    std::cerr << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "icedem: out of memory (the scene is too large for this machine; icedem info SCENE estimates it)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "icedem: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
