#pragma once
#include <string>
#include <vector>

namespace icedem::app {

struct BenchOptions {
  std::vector<long long> sizes{100000};
  std::vector<std::string> backends{"auto"};
  int steps = 200;
  int warmup = 20;
  std::string json;    // write results here when set
  std::string scene;   // also time this scene, with and without its legs
  std::string run;     // also time the state of this run folder's last checkpoint
  bool phases = true;  // time the parts of the step after each run
  int phase_steps = 20;
  int render_width = 0, render_height = 0;  // > 0: also time the frames of --scene at this size
  int render_frames = 20;
  // Draw the spheres of the --render frames each of these ways (render.spheres: "auto",
  // "compute", "raster"), side by side in one run; empty: the scene's own.
  std::vector<std::string> render_spheres;
  std::vector<double> skins;  // also time the --run state with these skin fractions (of the diameter)
  // Time each sheet and --scene case in each of these bond-share modes ("auto", "gathered",
  // "recomputed"), side by side in one run; empty: the case's own mode only.
  std::vector<std::string> bond_shares;
  // And with each of these CUDA threads a particle (physics::SimParams::particle_lanes; 0:
  // auto); empty: the case's own width only.
  std::vector<int> lanes;
  // And with the kick fused into the force pass or not ("off", "on": physics::SimParams::
  // fused_kick, which acts with recomputed shares); empty: the case's own.
  std::vector<std::string> fused_kick;
};

int run_bench(const BenchOptions& o);

}  // namespace icedem::app
