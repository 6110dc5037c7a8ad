#pragma once
// Virtual laboratory tests on bonded specimens at a scene's resolution, and the calibration
// of bond strengths against target macro strengths (docs/calibration.md).
#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/core/material.h"
#include "sim/core/ridge.h"

namespace icedem {

// The lattice's own cross-section: `columns` particle lines along the specimen, each standing
// for D^2/sqrt(2) of section (row spacing x layer spacing of the hexagonal packing), and the
// second moment of those lines about the section's centroid (layers lumped at their heights).
struct LatticeSection {
  int columns = 0;
  double area = 0;     // m^2
  double inertia = 0;  // m^4, about the horizontal axis across the specimen
};

struct SpecimenResult {
  double strength = 0;    // Pa: flexural (three-point bending) or compressive (uniaxial), nominal section
  double modulus = 0;     // Pa: from the initial stiffness, on the nominal section (b x h)
  double peak_force = 0;  // N
  double stiffness = 0;   // N/m: initial slope of load over the specimen's own deformation
  double poisson = 0;     // compression: lateral over axial strain in the elastic range
  double span = 0;        // m: bending span, or compressed length
  LatticeSection section;
  int particles = 0;
  int layers = 0;
};

struct BendingSetup {
  double span_over_thickness = 8.0;
  double speed = 0.01;        // m/s, the loading roller
  double elastic_only = 0.0;  // > 0: stop at this fraction (> 0.3) of the failure deflection (an elastic test)
};

// Three-point bending of a beam of thickness h and four rows' width on true simple supports:
// two frictionless rigid rollers (cylinders of radius R across the beam) under its bottom
// layer, one line contact each and free rotation, and a third rigid frictionless roller that
// pushes mid-span down at `speed`. sigma_f = 3 P L / (2 b h^2) at the peak load P; the
// stiffness is P over the beam's own mid-span deflection (bottom layer at mid-span against
// the bottom layer over the supports), so the rollers' contact compliance does not count;
// E = k L^3 / (48 I) on the nominal section b h^3 / 12.
SpecimenResult three_point_bending(const IceMaterial& m, double diameter, double thickness, Backend b,
                                   const BendingSetup& setup = {});

// Unconfined uniaxial compression of a block 2 h long, h wide and h thick between two
// frictionless rigid platens (one fixed, one moving at 0.01 m/s); its sides are free.
// sigma_c = P / (w h); the stiffness is P over the block's own shortening (its end columns'
// mean positions); E = k L / (w h); Poisson's ratio from the widening of its lateral faces.
// `rows` > 0: a block that many particle rows wide instead (the bending beam's section).
SpecimenResult uniaxial_compression(const IceMaterial& m, double diameter, double thickness, Backend b, int rows = 0);

struct CalibrationStep {
  double tensile_factor, shear_factor, compressive_factor;
  SpecimenResult flexural, compressive;
};

struct CalibrationResult {
  IceMaterial material;  // the targets with the calibrated tensile_factor and shear_factor
  std::vector<CalibrationStep> steps;
  bool converged = false;
};

// From the default factors (IceMaterial{}), scales tensile_factor until the macro flexural
// strength hits m.flexural_strength, and
// shear_factor and compressive_factor together until the macro compressive strength hits
// m.compressive_strength, both within `tolerance`, by steps factor <- factor target/measured.
CalibrationResult calibrate(const IceMaterial& m, double diameter, double thickness, Backend b, double tolerance = 0.05,
                            int max_iterations = 12);

// Direct shear of ridge keel rubble (docs/calibration.md, "Keel rubble"): a box of blocks made
// as the ridge makes its keel (rubble_block cells of the ridge's block size, turned by
// block_tilt_deg, thinned to the porosity, freeze bonds where asked), split at mid-height into
// two halves of rigid frictionless walls (stacks of rods). A servo platen on top holds the
// normal stress (a compliant fixture with a preload); the upper half moves along x at `speed`.
// The shear stress is the upper walls' push, less the lab damping's drag on the rubble above
// the halves' plane (which the walls push along too), over the halves' shared area; each
// test's peak over the travel gives one point of the Mohr-Coulomb line
// tau = c + sigma tan(phi), fitted by least squares over the normal stresses.
struct ShearPoint {
  double normal_stress = 0;          // Pa, on the halves' shared area at the peak (the fit's sigma)
  double mean_normal_stress = 0;     // Pa, over the travel (the servo's hold of the asked stress)
  double peak_shear = 0;             // Pa
  double peak_drag_shear = 0;        // Pa: the damping's drag taken off the walls' push at the peak
  double travel_at_peak = 0;         // m
  double dilation = 0;               // m: the platen's rise at the peak, from the consolidated height
  double consolidation = 0;          // m: how far the platen pressed the rubble down before shearing
  double porosity_consolidated = 0;  // the rubble's porosity at the consolidated height
  int settled_freeze_bonds = 0;      // freeze bonds made after the consolidation (ridge.freeze = "settled")
  // The estimate of c that shears nothing (docs/calibration.md, "The freeze bonds across the
  // plane"): the freeze bonds that hold across the halves' plane when the shear starts, each
  // at its shear strength share tau A_b, over the plane's area.
  int plane_freeze_bonds = 0;
  double plane_bond_cohesion = 0;  // Pa
  // The platen's rise per metre of travel at the peak (slope_near over kPeakRateTravel either
  // side of it, ShearBoxSetup::peak_rate_travel; NaN with too few readings): the dilation rate
  // dy/dx of Taylor's correction.
  double dilation_rate = std::nan("");
};

// Freeze bonds (bonds joining two bodies) that hold and cross the plane z = z_plane: their
// count and the sum of their strengths (their shares of the ice's). `body`: each particle's.
struct PlaneBonds {
  int count = 0;
  double strength = 0;
};
PlaneBonds freeze_bonds_across(const HostState& s, const std::vector<long long>& body, double z_plane);

// One reading of a shear test (every kChunk steps, the means over them): the upper half's
// travel past the specimen, the shear and normal stresses on the shrinking shared area, the
// platen's rise from where the consolidation left it, and the force on each fixture (N, from
// the particles: the halves' walls and rods, the platen).
struct ShearCurveRow {
  std::size_t test = 0;
  double travel = 0, shear_stress = 0, normal_stress = 0, platen_rise = 0;
  physics::Vec3 lower_half{}, upper_half{}, platen{};
  // The lab's mass-proportional damping (m c_lin v, against the box's frame) along x at the
  // reading's end, N: on the particles above the halves' plane (taken off the upper walls'
  // push) and on all of them (what the fixtures' x forces leave unbalanced).
  double upper_drag = 0, total_drag = 0;
};

// The default windows of the rates at the peaks (ShearPoint::dilation_rate,
// BiaxialPoint::dilatancy): 0.05 m of the shear box's travel (a tenth of a block) and 1% of
// the compression's axial strain, either side; an assumption, with its sensitivity run in
// docs/calibration.md ("Through stress-dilatancy").
constexpr double kPeakRateTravel = 0.05, kPeakRateStrain = 0.01;

struct ShearBoxSetup {
  int blocks_long = 8, blocks_wide = 4, blocks_high = 4;  // the box, in block sizes
  std::vector<double> normal_stresses{5e3, 10e3, 20e3};   // Pa
  double speed = 0.05;                                    // m/s, the upper half
  double travel_fraction = 0.1;                           // of the box's length
  double peak_rate_travel = kPeakRateTravel;              // m either side of the peak, for its dilation rate
  // The specimen's fabric turned about the box's width axis (y): the lattice's layers and the
  // blocks' seed lattice (rubble_block) stand at this angle to the shear plane before the box
  // is cut from them; 0 (as the ridge builds its keel): the layers along the plane, 90: across
  // it (and along the compression's platen, keel_biaxial). Degrees, in [0, 90].
  double bedding_deg = 0;
  // Called after each test (its index, the tests' count, its point, wall seconds so far).
  std::function<void(std::size_t, std::size_t, const ShearPoint&, double)> progress;
  // Called at every reading of every test (the shear curves; icedem calibrate --curve).
  std::function<void(const ShearCurveRow&)> curve;
};

struct KeelStrength {
  std::vector<ShearPoint> points;
  double cohesion = 0;             // Pa, the fit's intercept
  double plane_bond_cohesion = 0;  // Pa, the tests' mean of ShearPoint::plane_bond_cohesion
  double friction_angle_deg = 0;   // the fit's slope, atan
  int particles = 0, blocks = 0, freeze_bonds = 0;
  double porosity = 0;                                   // realised in the box
  double box_length = 0, box_width = 0, box_height = 0;  // m, inside the walls
};

// The box's rubble, as the ridge makes its keel. `solid_fraction`: the lattice's
// (lattice_solid_fraction of the scene's sheet), so that the box holds the keel's porosity in
// the scene's own measure. Throws std::invalid_argument (key ridge.porosity) where the turned
// blocks leave more voids than asked.
struct KeelSpecimen {
  HostState state;
  physics::Vec3 lo, hi;  // the lattice's extent before the rubble steps (the box's inside, less R)
  int blocks = 0, freeze_bonds = 0;
  double porosity = 0;
  // ridge.freeze = "settled": each test freezes the rubble after its consolidation
  // (freeze_settled_bonds over `body`, each particle's block).
  bool freeze_settled = false;
  double freeze_strength = 0, freeze_gap = 0;
  std::vector<long long> body;
};
KeelSpecimen keel_specimen(double diameter, const RidgeSpec& ridge, double block_size, double solid_fraction,
                           const ShearBoxSetup& setup = {});

KeelStrength keel_direct_shear(const IceMaterial& m, double diameter, const KeelSpecimen& specimen, Backend b,
                               const ShearBoxSetup& setup = {});
KeelStrength keel_direct_shear(const IceMaterial& m, double diameter, const RidgeSpec& ridge, double block_size,
                               double solid_fraction, Backend b, const ShearBoxSetup& setup = {});

// Plane-strain (biaxial) compression of the same rubble (docs/calibration.md, "Keel rubble:
// the round trip"): the box's floor, its side walls (y) and one end wall (x low) are rigid
// and frictionless; the other end wall is a servo (a compliant fixture with a preload) that
// holds the confining stress sigma_3, and the platen, after consolidating the rubble at
// sigma_3, moves down at `speed` to `strain` of the height. Each test's peak axial stress
// sigma_1, with the confining stress measured at that moment, is a point that a Mohr-Coulomb
// material of cohesion c and friction angle phi reaches at
// sigma_1 = sigma_3 K_p + 2 c sqrt(K_p), K_p = tan^2(45 deg + phi / 2) (mohr_coulomb_major_stress).
struct BiaxialPoint {
  double confining_stress = 0;               // Pa, sigma_3 on the servo wall at the peak
  double peak_axial_stress = 0;              // Pa, sigma_1 on the platen
  double strain_at_peak = 0;                 // axial
  double consolidation = 0;                  // m: how far the platen pressed the rubble down at sigma_3
  double consolidated_confining_stress = 0;  // Pa, on the servo wall over the consolidation's last 0.05 s
  int settled_freeze_bonds = 0;              // as ShearPoint's
  // Rowe's dilatancy at the peak, D = -d eps_3 / d eps_1 (compression positive: the servo
  // wall's outward strain per axial strain, slope_near over kPeakRateStrain either side of the
  // peak, BiaxialSetup::peak_rate_strain; D > 1 where the rubble dilates, 1 at constant volume;
  // NaN with too few readings).
  double dilatancy = std::nan("");
};
struct BiaxialSetup {
  std::vector<double> confining_stresses{5e3, 10e3};  // Pa
  double speed = 0.05;                                // m/s, the platen
  double strain = 0.1;                                // the axial strain the test runs to
  double peak_rate_strain = kPeakRateStrain;          // axial strain either side of the peak, for its dilatancy
  std::function<void(std::size_t, std::size_t, const BiaxialPoint&, double)> progress;  // as ShearBoxSetup's
};
struct KeelBiaxial {
  std::vector<BiaxialPoint> points;
  // sigma_1 = a + b sigma_3 fitted by least squares (two or more points): K_p = b,
  // phi = 2 atan(sqrt(K_p)) - 90 deg, c = a / (2 sqrt(K_p)); NaN for one point or b <= 0.
  double cohesion = std::nan(""), friction_angle_deg = std::nan("");
};
KeelBiaxial keel_biaxial(const IceMaterial& m, double diameter, const KeelSpecimen& specimen, Backend b,
                         const BiaxialSetup& setup = {});
// The cohesionless reading of one compression peak: the secant friction angle,
// asin((sigma_1 - sigma_3) / (sigma_1 + sigma_3)), and the normal stress on the failure plane
// it gives, (sigma_1 + sigma_3) / 2 - (sigma_1 - sigma_3) / 2 sin(phi_s) (Mohr's circle
// touching the line tau = sigma tan(phi_s)); both Pa and degrees.
double secant_friction_angle_deg(double sigma_1, double sigma_3);
double failure_plane_normal_stress(double sigma_1, double sigma_3);
// The line sigma_1 = a + b sigma_3 through k.points (least squares) as c and phi (above).
void fit_compression_line(KeelBiaxial& k);
// sigma_1 at failure of a Mohr-Coulomb material under the confining stress sigma_3 (Pa).
double mohr_coulomb_major_stress(double cohesion, double friction_angle_deg, double sigma_3);

// Stress-dilatancy: the friction a peak shows once the work that its dilation does against
// the confinement is taken off, a reading of the rubble that should not depend on the test's
// stress path where the peak angles do (docs/calibration.md, "Through stress-dilatancy").
// The shear box, Taylor's energy correction (D. W. Taylor, 1948, Fundamentals of Soil
// Mechanics, Wiley, ch. 14): tan(phi) = tau / sigma - dy/dx.
double taylor_friction_angle_deg(double tau, double sigma, double dilation_rate);
// Plane-strain compression, Rowe's relation (P. W. Rowe, 1962, Proc. R. Soc. A 269, 500-527):
// sigma_1 / sigma_3 = tan^2(45 deg + phi_f / 2) D, so phi_f = 2 atan(sqrt(sigma_1 / (sigma_3 D)))
// - 90 deg; NaN for D <= 0 or NaN.
double rowe_friction_angle_deg(double sigma_1, double sigma_3, double dilatancy);
// The least-squares slope dy/dx of the readings (x, y) with |x - x0| <= half_width; NaN with
// fewer than three of them: a rate at a test's peak.
double slope_near(const std::vector<std::array<double, 2>>& xy, double x0, double half_width);

// The acceptance of a keel's fitted cohesion against its target: within 2 kPa or 20%.
constexpr double kKeelCohesionTolerance = 2e3, kKeelCohesionRelTolerance = 0.2;

// The freeze bonds' strength share that gives a keel cohesion c_target (ridge.freeze =
// "settled", docs/calibration.md, "Solving the freeze share"). measure(share) returns the
// fitted c (Pa) of the rubble frozen at that share. From `start`, the share moves by the
// secant through the last two trials, or by the proportional step share c_target / c from
// the first trial (or where the secant does not rise, or c <= 0: then 4 share), kept within
// a factor 4 of the last share and in (0, 1], until |c - c_target| <= max(abs_tol, rel_tol
// c_target) or max_trials trials.
struct ShareTrial {
  double share = 0, cohesion = 0;
};
struct ShareSolve {
  std::vector<ShareTrial> trials;
  bool converged = false;
};
ShareSolve solve_freeze_share(const std::function<double(double)>& measure, double c_target, double start,
                              double abs_tol, double rel_tol, int max_trials);

// The calibration as JSON (docs/calibration.md, "Stored calibrations"): resolution, targets,
// every iteration's factors and measured strengths, moduli and Poisson's ratio, and the
// result.
std::string calibration_json(const CalibrationResult& r, const std::string& scene, double diameter, double thickness,
                             Backend b);

}  // namespace icedem
