// The icedem command line.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "app/bench.h"
#include "sim/backend/stepper.h"

int main(int argc, char** argv) {
  CLI::App app{"icedem: GPU discrete-element simulation of level ice on offshore structures"};
  app.set_version_flag("--version", std::string(ICEDEM_VERSION) + " (" + ICEDEM_COMMIT + ")");
  app.require_subcommand(1);

  icedem::app::BenchOptions bench;
  auto* b = app.add_subcommand("bench", "Measure particle-steps per second on a torn two-layer sheet");
  b->add_option("--particles,-n", bench.sizes, "Sheet sizes (particles), one run each")->expected(1, -1);
  b->add_option("--backend", bench.backends, "Backends: auto, cpu, cuda")->expected(1, -1);
  b->add_option("--steps", bench.steps, "Timed steps")->check(CLI::PositiveNumber);
  b->add_option("--warmup", bench.warmup, "Untimed steps first")->check(CLI::NonNegativeNumber);
  b->add_option("--json", bench.json, "Write the results as JSON to this file");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*b) return icedem::app::run_bench(bench);
  } catch (const icedem::SimulationError& e) {
    std::cerr << "icedem: simulation stopped: " << e.what() << "\n";
    return 3;
  } catch (const std::invalid_argument& e) {
    std::cerr << "icedem: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "icedem: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
