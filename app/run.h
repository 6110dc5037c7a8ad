#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/io/checkpoint.h"
#include "sim/scene/setup.h"

namespace icedem::app {

// Exit codes: 0 ok, 2 bad input (scene, options, files, checkpoint), 3 the simulation stopped
// (blow-up), 130 interrupted (a checkpoint was written), 1 other failures (I/O, device).
struct RunOptions {
  std::string scene;
  std::string backend = "auto";
  std::string out;  // default: out/<scene name>
  std::vector<std::string> sets;
  double duration = 0;  // 0: the scene's
  bool force = false;
  std::string resume;    // run folder to continue from its checkpoint
  std::string only_leg;  // keep only this leg (the one-leg reference of a shielding study)
  double lead = 0;       // with only_leg: move it lead x drive speed upstream (scene time.lead)
};

int run_scene(const RunOptions& o);

// The path of this icedem binary (/proc/self/exe), for the commands it writes or starts.
std::string icedem_path();

// The checksum a run's checkpoints carry: of its resolved scene without time.duration (which
// `--resume --duration` may change).
std::uint32_t scene_checksum(scene::SceneDesc d);

// A run folder's scene and its last checkpoint (DIR/resolved.toml, DIR/checkpoint.bin):
// `sim` is built from the scene and holds the checkpoint's state, `sim.options.resume`
// points at `snap`. Returns "" or the reason the folder cannot be continued.
struct CheckpointedRun {
  scene::SceneDesc scene;
  std::string resolved;  // the text of resolved.toml
  std::uint32_t scene_crc = 0;
  scene::Simulation sim;
  StepperSnapshot snap;
  io::RunRecord record;  // the loads and jam counts up to the checkpoint, full precision
};
std::string load_checkpointed_run(const std::string& dir, CheckpointedRun& r);
// `icedem summary RUN_DIR`: summary.json recomputed from the run's loads.csv and jam.csv (an
// interrupted run has none); an existing one is replaced only with `force`. With a window
// (`from` and/or `to`, s) the statistics cover the samples in [from, to] only and go to
// `output` (default RUN_DIR/summary-FROM-TOs.json), never to summary.json.
struct SummaryWindow {
  std::optional<double> from, to;
  std::string output;
};
std::string window_name(const SummaryWindow& w);  // "6-30s", "0-12s", "6s-end"
int summarise_run(const std::string& dir, bool force, const SummaryWindow& w = {});
// "673 x 364 x 17 cells of 0.275 m, covering 100% of the ice's 75 m drift" (icedem info, log).
std::string grid_description(const scene::Simulation& sim);
int info_scene(const std::string& scene, const std::vector<std::string>& sets);
int validate_scene(const std::string& scene, const std::vector<std::string>& sets);

}  // namespace icedem::app
