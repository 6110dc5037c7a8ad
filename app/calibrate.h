#pragma once
#include <string>
#include <vector>

namespace icedem::app {
// `icedem calibrate SCENE [--json FILE]`: virtual three-point bending on simple supports and
// unconfined uniaxial compression at the scene's particle size; solves for the bond strength
// factors that give the scene's flexural and compressive strengths within 5%, prints them as
// an [ice] table and, with `json`, writes the whole calibration there (a new file: an existing
// one is refused unless `force` and it is an icedem calibration).
int calibrate_scene(const std::string& scene, const std::vector<std::string>& sets, const std::string& backend,
                    const std::string& json = "", bool force = false);

// `icedem calibrate SCENE --keel [--json FILE]`: the direct shear test of the scene's ridge
// keel rubble (keel_direct_shear with the [ridge] table's blocks, tilt, porosity and freeze
// bonds) at normal stresses about the keel's own overburden; prints each test, the fitted
// cohesion and friction angle beside the scene's keel_cohesion and keel_friction_angle_deg (the
// ISO 19906 inputs), and writes them as JSON with `json`. Exit 0 when both lie within the
// tolerance of the targets (cohesion: 20% or 2 kPa, friction angle: 3 degrees), 1 when not, 2
// on bad input. `specimens` > 1: as many specimens (the ridge's seed, seed + 1, ...), each
// fitted, and the mean, standard deviation and 95% interval of c and phi over them (the mean
// is held to the targets). `box`: the box's length, width and height in blocks (each 2 to 64).
// `round_trip`: each specimen is also compressed in plane strain (keel_biaxial) at half and
// twice the overburden, its peaks set beside the shear fit's Mohr-Coulomb prediction.
// `solve_share` (ridge.freeze = "settled", keel_cohesion > 0): the freeze bonds' strength
// share that gives keel_cohesion (solve_freeze_share, at most `max_trials` trials of every
// specimen), printed as a [ridge] table; the report and the JSON are the last trial's.
// `curve`: every shear test's readings into this new CSV file (ShearCurveRow: travel,
// stresses, the platen's rise and the force on each fixture), a row a reading.
// `normal_kpa`: the shear tests' normal stresses (kPa, at least two, positive and apart);
// empty: half, once and twice the keel's buoyant overburden (at least 2 kPa).
// `rate_window`: a factor (positive) on the windows of the rates at the peaks
// (kPeakRateTravel, kPeakRateStrain), for their sensitivity.
int calibrate_keel(const std::string& scene, const std::vector<std::string>& sets, const std::string& backend,
                   const std::string& json = "", bool force = false, int specimens = 1,
                   const std::vector<int>& box = {8, 4, 4}, bool round_trip = false, bool solve_share = false,
                   int max_trials = 6, const std::string& curve = "", const std::vector<double>& normal_kpa = {},
                   double rate_window = 1.0);
}  // namespace icedem::app
