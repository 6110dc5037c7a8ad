#pragma once
// summary.json, built in one place for `icedem run` (at the end of a run) and `icedem summary`
// (recomputed from a run's CSV files): the head that names the run, the loads of every leg with
// their ISO 19906 references, base shear and overturning moment, shielding ratios, jamming, and
// the floes of the final state.
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/io/floe_sizes.h"
#include "sim/io/run_output.h"
#include "sim/scene/scene.h"

namespace icedem::app {

// What names the run: icedem's version and commit, the scene file, the scene's name, the
// sizes, the time step and how far the record goes.
struct SummaryHead {
  std::string scene_path;
  std::size_t particles = 0, bonds = 0;
  double dt = 0, simulated_s = 0, load_interval_s = 0;
  std::size_t load_samples = 0;
};
nlohmann::json summary_head(const scene::SceneDesc& d, const SummaryHead& h);

// Loads (per leg with the ISO 19906 reference, base shear, overturning moment), the rear legs'
// ratios to the front leg, and with jam counts the jamming block; returns the jamming line for
// the log ("" without jam counts).
std::string add_load_summary(nlohmann::json& summary, const scene::SceneDesc& d, const io::LoadSummary& ls,
                             const std::vector<JamStats>* jams, double jam_interval,
                             const std::vector<std::pair<double, double>>& zone, double particle_mass);

// The floes block of the final state; `speed`: the drift speed (the implied breaking period is
// along_mean / speed).
nlohmann::json floes_json(const io::FloeSummary& f, double at_s, double thickness, double speed);

// A period the record does not define (fewer than two peaks or events) is "undefined".
std::string period_text(double s);

}  // namespace icedem::app
