// `icedem bench`: particle-steps per second (particles x steps / wall second) of the
// benchmark sheet on each backend.
#include "app/bench.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "sim/backend/stepper.h"
#include "sim/core/bench_sheet.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

namespace icedem::app {

int run_bench(const BenchOptions& o) {
  std::ostringstream json;
  json << "{\n  \"icedem\": \"" << ICEDEM_VERSION << "\",\n  \"commit\": \"" << ICEDEM_COMMIT
       << "\",\n  \"results\": [";
  bool first = true;
  std::printf("%-6s %10s %10s %7s %9s %10s %14s %9s  %s\n", "backend", "particles", "bonds", "steps",
              "wall_s", "ms/step", "particle-st/s", "B/part", "device");
  for (const std::string& bname : o.backends) {
    const Backend b = parse_backend(bname);
    for (long long n : o.sizes) {
      BenchSheet sheet = make_bench_sheet(n);
      auto stepper = make_stepper(b, sheet.state, sheet.params);
      stepper->step(o.warmup);
      HostState probe = sheet.state;
      stepper->download(probe);  // also a device sync before timing
      const auto t0 = std::chrono::steady_clock::now();
      stepper->step(o.steps);
      stepper->download(probe);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double np = static_cast<double>(sheet.state.size());
      const double rate = np * o.steps / wall;
      const double bpp = static_cast<double>(stepper->device_bytes()) / np;
      const auto broken = probe.count_bonds(physics::kBondBroken);
      std::printf("%-6s %10.0f %10zu %7d %9.3f %10.4f %14.4e %9.0f  %s\n",
                  backend_name(stepper->backend()).c_str(), np, sheet.state.bonds.size(), o.steps, wall,
                  1e3 * wall / o.steps, rate, bpp, stepper->device_name().c_str());
      json << (first ? "\n" : ",\n") << "    {\"backend\": \"" << backend_name(stepper->backend())
           << "\", \"device\": \"" << stepper->device_name() << "\", \"particles\": " << sheet.state.size()
           << ", \"bonds\": " << sheet.state.bonds.size() << ", \"steps\": " << o.steps
           << ", \"wall_s\": " << wall << ", \"particle_steps_per_s\": " << rate
           << ", \"device_bytes_per_particle\": " << bpp << ", \"dt\": " << sheet.params.step.dt
           << ", \"rebuilds\": " << stepper->counters().rebuilds << ", \"broken_bonds\": " << broken << "}";
      first = false;
    }
  }
  if (!o.scene.empty()) {
    // The cost of the legs: the scene's first steps with its structure and without, in one run.
    const scene::SceneDesc d = scene::load_scene(o.scene);
    const scene::Simulation sim = scene::build_simulation(d);
    double rates[2] = {0, 0};
    for (int with_legs = 1; with_legs >= 0; --with_legs) {
      StepperOptions opt = sim.options;
      if (!with_legs) opt.structure = Structure{};
      auto st = make_stepper(parse_backend(o.backends.front()), sim.state, sim.params, opt);
      st->step(o.warmup);
      HostState probe = sim.state;
      st->download(probe);
      const auto t0 = std::chrono::steady_clock::now();
      st->step(o.steps);
      st->download(probe);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      rates[with_legs] = static_cast<double>(sim.state.size()) * o.steps / wall;
      std::printf("%-6s %10zu %10zu %7d %9.3f %10.4f %14.4e %9.0f  %s (%s, %zu members)\n",
                  backend_name(st->backend()).c_str(), sim.state.size(), sim.state.bonds.size(), o.steps, wall,
                  1e3 * wall / o.steps, rates[with_legs], static_cast<double>(st->device_bytes()) / sim.state.size(),
                  d.name.c_str(), with_legs ? "with legs" : "legs removed",
                  with_legs ? d.structure.members.size() : std::size_t{0});
      json << (first ? "\n" : ",\n") << "    {\"scene\": \"" << d.name << "\", \"legs\": " << (with_legs ? "true" : "false")
           << ", \"backend\": \"" << backend_name(st->backend()) << "\", \"device\": \"" << st->device_name()
           << "\", \"particles\": " << sim.state.size() << ", \"steps\": " << o.steps << ", \"wall_s\": " << wall
           << ", \"particle_steps_per_s\": " << rates[with_legs] << "}";
      first = false;
    }
    std::printf("legs cost %.1f%% of the step (throughput with legs / without = %.3f)\n",
                100.0 * (rates[0] / rates[1] - 1.0), rates[1] / rates[0]);
  }
  json << "\n  ]\n}\n";
  if (!o.json.empty()) {
    std::ofstream f(o.json);
    if (!f) {
      std::cerr << "icedem bench: cannot write " << o.json << "\n";
      return 1;
    }
    f << json.str();
  }
  return 0;
}

}  // namespace icedem::app
