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

// The options of `icedem calibrate SCENE --keel` (calibrate_keel, below).
struct KeelRunOptions {
  std::string json;  // write the calibration here (a new file; an earlier calibration with `force`)
  bool force = false;
  int specimens = 1;               // seeds: the ridge's seed, seed + 1, ...
  std::vector<int> box{8, 4, 4};   // the box's length, width and height in blocks (each 2 to 64)
  bool round_trip = false;         // each specimen also compressed in plane strain
  bool solve_share = false;        // solve the settled freeze bonds' strength share for keel_cohesion
  int max_trials = 6;              // of every specimen, with solve_share
  std::string curve;               // every shear test's readings into this new CSV file
  std::vector<double> normal_kpa;  // the shear tests' normal stresses (kPa); empty: about the overburden
  double rate_window = 1.0;        // a factor on the windows of the rates at the peaks
  double bedding_deg = 0;          // the specimen's fabric turned about y (ShearBoxSetup::bedding_deg)
};

// `icedem calibrate SCENE --keel [--json FILE]`: the direct shear test of the scene's ridge
// keel rubble (keel_direct_shear with the [ridge] table's blocks, tilt, porosity and freeze
// bonds) at normal stresses about the keel's own overburden; prints each test, the fitted
// cohesion and friction angle beside the scene's keel_cohesion and keel_friction_angle_deg (the
// ISO 19906 inputs), and writes them as JSON with `json`. Exit 0 when both lie within the
// tolerance of the targets (cohesion: 20% or 2 kPa, friction angle: 3 degrees), 1 when not, 2
// on bad input. `specimens` > 1: as many specimens, each fitted, and the mean, standard
// deviation and 95% interval of c and phi over them (the mean is held to the targets).
// `round_trip`: each specimen is also compressed in plane strain (keel_biaxial) at half and
// twice the overburden, its peaks set beside the shear fit's Mohr-Coulomb prediction.
// `solve_share` (ridge.freeze = "settled", keel_cohesion > 0): the freeze bonds' strength
// share that gives keel_cohesion (solve_freeze_share, at most `max_trials` trials of every
// specimen), printed as a [ridge] table; the report and the JSON are the last trial's.
// `curve`: a row a reading (ShearCurveRow: travel, stresses, the platen's rise and the force
// on each fixture). `normal_kpa`: at least two, positive and apart; empty: half, once and twice
// the keel's buoyant overburden (at least 2 kPa). `rate_window`: a factor (positive) on
// kPeakRateTravel and kPeakRateStrain, for their sensitivity. `bedding_deg` (0 to 90): the
// specimen's layers and blocks turned to cross the shear plane (at 90 across it, and along
// the compression's platen), the test of the fabric's anisotropy.
int calibrate_keel(const std::string& scene, const std::vector<std::string>& sets, const std::string& backend,
                   const KeelRunOptions& options = {});
}  // namespace icedem::app
