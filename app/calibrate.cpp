#include "app/calibrate.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "app/ensemble.h"
#include "sim/calibration/calibration.h"
#include "sim/io/run_folder.h"
#include "sim/scene/scene_toml.h"

namespace icedem::app {

namespace {
// An existing file may be replaced only when asked and when it is a calibration icedem wrote.
std::string why_not_replace(const std::string& json, bool force) {
  if (!std::filesystem::exists(json)) return "";
  if (!force) return json + " exists (pass --force to replace an earlier calibration)";
  std::ifstream f(json);
  std::stringstream text;
  text << f.rdbuf();
  if (text.str().find("\"icedem_calibration\"") == std::string::npos)
    return json + " exists and is not an icedem calibration: not replaced";
  return "";
}
// True (and says why) when `json` is asked for and may not be written.
bool json_refused(const std::string& json, bool force) {
  const std::string why = json.empty() ? "" : why_not_replace(json, force);
  if (!why.empty()) std::fprintf(stderr, "icedem calibrate: %s\n", why.c_str());
  return !why.empty();
}
}  // namespace

int calibrate_scene(const std::string& path, const std::vector<std::string>& sets, const std::string& backend,
                    const std::string& json, bool force) {
  if (json_refused(json, force)) return 2;
  const scene::SceneDesc d = scene::load_scene(path, sets);
  const double D = d.sheet.spec.diameter, h = d.sheet.spec.thickness;
  std::printf("calibrating %s: h = %g m, D = %g m (h/D = %.2f); targets sigma_f = %.3g MPa, sigma_c = %.3g MPa\n",
              path.c_str(), h, D, h / D, d.ice.flexural_strength / 1e6, d.ice.compressive_strength / 1e6);
  if (h / D < 4.5)
    std::printf("note: h/D < 4.5, where bonded-particle flexural strength depends strongly on resolution\n");
  const Backend b = parse_backend(backend);
  const CalibrationResult r = calibrate(d.ice, D, h, b);
  std::printf("%4s %12s %10s %10s %12s %11s %12s %11s %8s\n", "iter", "tensile_fac", "shear_fac", "compr_fac",
              "sigma_f MPa", "E_flex GPa", "sigma_c MPa", "E_comp GPa", "poisson");
  for (std::size_t k = 0; k < r.steps.size(); ++k) {
    const auto& s = r.steps[k];
    std::printf("%4zu %12.4f %10.4f %10.4f %12.4f %11.3f %12.4f %11.3f %8.3f\n", k + 1, s.tensile_factor,
                s.shear_factor, s.compressive_factor, s.flexural.strength / 1e6, s.flexural.modulus / 1e9,
                s.compressive.strength / 1e6, s.compressive.modulus / 1e9, s.compressive.poisson);
  }
  if (!json.empty()) {
    io::write_file_atomic(json, calibration_json(r, path, D, h, b));
    std::printf("calibration written to %s\n", json.c_str());
  }
  if (!r.converged) {
    std::printf("did not converge within 5%% in %zu iterations\n", r.steps.size());
    return 1;
  }
  std::printf(
      "converged: put these in the scene's [ice] table\n[ice]\ntensile_factor = %.4f\nshear_factor = %.4f\n"
      "compressive_factor = %.4f\n",
      r.material.tensile_factor, r.material.shear_factor, r.material.compressive_factor);
  return 0;
}

int calibrate_keel(const std::string& path, const std::vector<std::string>& sets, const std::string& backend,
                   const KeelRunOptions& options) {
  const std::string &json = options.json, &curve = options.curve;
  const bool force = options.force, round_trip = options.round_trip, solve_share = options.solve_share;
  const int specimens = options.specimens, max_trials = options.max_trials;
  const std::vector<int>& box = options.box;
  const std::vector<double>& normal_kpa = options.normal_kpa;
  const double rate_window = options.rate_window;
  if (json_refused(json, force)) return 2;
  if (!(rate_window > 0)) {
    std::fprintf(stderr, "icedem calibrate: %s: --peak-rate-window %g: must be positive\n", path.c_str(), rate_window);
    return 2;
  }
  if (!(options.bedding_deg >= 0 && options.bedding_deg <= 90)) {
    std::fprintf(stderr, "icedem calibrate: %s: --bedding-deg %g: must be in [0, 90] degrees\n", path.c_str(),
                 options.bedding_deg);
    return 2;
  }
  if (!normal_kpa.empty()) {
    std::vector<double> sorted = normal_kpa;
    std::sort(sorted.begin(), sorted.end());
    const char* why = sorted.size() < 2                                        ? "needs at least two stresses"
                      : !(sorted.front() > 0) || !std::isfinite(sorted.back()) ? "needs positive, finite stresses"
                      : std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()
                          ? "needs stresses apart (one is given twice)"
                          : nullptr;
    if (why) {
      std::fprintf(stderr, "icedem calibrate: %s: --normal-stresses %s (kPa)\n", path.c_str(), why);
      return 2;
    }
  }
  if (!curve.empty() && std::filesystem::exists(curve)) {  // never over a file, whoever wrote it
    std::fprintf(stderr, "icedem calibrate: --curve: %s exists; give a new file name\n", curve.c_str());
    return 2;
  }
  if (box.size() != 3 || *std::min_element(box.begin(), box.end()) < 2 ||
      *std::max_element(box.begin(), box.end()) > 64) {
    std::fprintf(stderr, "icedem calibrate: --box must be three block counts LxWxH, each in [2, 64]\n");
    return 2;
  }
  if (specimens < 1 || specimens > 100) {
    std::fprintf(stderr, "icedem calibrate: --specimens must be in [1, 100] (is %d)\n", specimens);
    return 2;
  }
  const scene::SceneDesc d = scene::load_scene(path, sets);
  if (!d.ridge.spec.enabled) {
    std::fprintf(stderr, "icedem calibrate: %s: --keel needs a [ridge] table (the keel's rubble to shear)\n",
                 path.c_str());
    return 2;
  }
  if (solve_share) {
    const char* why = !d.ridge.spec.freeze_settled
                          ? "needs ridge.freeze = \"settled\" (as built, the share sets no cohesion)"
                      : !(d.ridge.keel_cohesion > 0) ? "needs a target ridge.keel_cohesion above 0 Pa"
                      : round_trip ? "and --round-trip do not go together (run --round-trip at the solved share)"
                                   : nullptr;
    if (why) {
      std::fprintf(stderr, "icedem calibrate: %s: --solve-share %s\n", path.c_str(), why);
      return 2;
    }
  }
  if (options.bedding_deg > 0 && d.ridge.spec.random_block_lattice) {
    std::fprintf(stderr,
                 "icedem calibrate: %s: --bedding-deg %g: has no use with ridge.block_lattice = \"random\" (the "
                 "rubble has no layers to turn)\n",
                 path.c_str(), options.bedding_deg);
    return 2;
  }
  const RidgeSpec& r = d.ridge.spec;
  const double D = d.sheet.spec.diameter, h = d.sheet.spec.thickness;
  const double block = r.block_size > 0 ? r.block_size : h;
  const bool plate = d.water.model == physics::kBuoyancyPlate;
  const double phi_l = lattice_solid_fraction(d.sheet.spec, plate);
  // The keel's buoyant overburden at its bottom, (1 - n)(rho_w - rho_i) g (keel depth -
  // consolidated layer's draft), sets the normal stresses: half, once and twice it, at least
  // 1 kPa apart.
  const double hc = r.consolidated_thickness > 0 ? r.consolidated_thickness : h;
  const double below = std::max(D, r.keel_depth - hc * d.ice.density / d.water.density);
  const double overburden = std::max(2e3, (1.0 - r.porosity) * (d.water.density - d.ice.density) * 9.81 * below);
  ShearBoxSetup setup;
  setup.peak_rate_travel = rate_window * kPeakRateTravel;
  setup.bedding_deg = options.bedding_deg;
  setup.blocks_long = box[0], setup.blocks_wide = box[1], setup.blocks_high = box[2];
  setup.progress = [](std::size_t test, std::size_t tests, const ShearPoint& q, double wall) {
    std::printf("  test %zu of %zu: sigma %.3g kPa, peak %.3g kPa at %.3f m of travel (%.0f s)\n", test + 1, tests,
                q.normal_stress / 1e3, q.peak_shear / 1e3, q.travel_at_peak, wall);
    std::fflush(stdout);
  };
  setup.normal_stresses = {0.5 * overburden, overburden, 2.0 * overburden};
  if (!normal_kpa.empty()) {
    setup.normal_stresses.clear();
    for (double s : normal_kpa) setup.normal_stresses.push_back(1e3 * s);
  }
  std::ofstream curve_file;
  int curve_specimen = 0;  // the specimen being sheared, for the curve's rows
  if (!curve.empty()) {
    curve_file.open(curve);
    if (!curve_file) {
      std::fprintf(stderr, "icedem calibrate: --curve: cannot write %s\n", curve.c_str());
      return 2;
    }
    curve_file << "specimen,test,normal_stress_asked_pa,travel_m,shear_stress_pa,normal_stress_pa,platen_rise_m,"
                  "lower_half_fx_n,lower_half_fy_n,lower_half_fz_n,upper_half_fx_n,upper_half_fy_n,upper_half_fz_n,"
                  "platen_fx_n,platen_fy_n,platen_fz_n,upper_drag_x_n,total_drag_x_n\n";
  }
  // Every reading: the curve's row (--curve), and a progress line every 30 s of wall, since a
  // test shears for minutes on two cores.
  auto last_progress = std::chrono::steady_clock::now();
  const double travel_total = setup.travel_fraction * setup.blocks_long * block;
  setup.curve = [&](const ShearCurveRow& row) {
    if (curve_file.is_open()) {
      char line[512];
      std::snprintf(
          line, sizeof line, "%d,%zu,%.6g,%.6f,%.6g,%.6g,%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n",
          curve_specimen + 1, row.test + 1, setup.normal_stresses[row.test], row.travel, row.shear_stress,
          row.normal_stress, row.platen_rise, row.lower_half.x, row.lower_half.y, row.lower_half.z, row.upper_half.x,
          row.upper_half.y, row.upper_half.z, row.platen.x, row.platen.y, row.platen.z, row.upper_drag, row.total_drag);
      curve_file << line;
      curve_file.flush();
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - last_progress >= std::chrono::seconds(30)) {
      last_progress = now;
      std::printf("    specimen %d, test %zu: sheared %.2f of about %.2f m, tau %.3g kPa at sigma %.3g kPa\n",
                  curve_specimen + 1, row.test + 1, row.travel, travel_total, row.shear_stress / 1e3,
                  row.normal_stress / 1e3);
      std::fflush(stdout);
    }
  };
  std::string stresses;  // "1, 2 and 4"
  for (std::size_t k = 0; k < setup.normal_stresses.size(); ++k) {
    char v[32];
    std::snprintf(v, sizeof v, "%.3g", setup.normal_stresses[k] / 1e3);
    stresses += (k == 0 ? "" : k + 1 == setup.normal_stresses.size() ? " and " : ", ") + std::string(v);
  }
  char bedding[64] = "";
  if (setup.bedding_deg > 0)
    std::snprintf(bedding, sizeof bedding, "; the layers turned %g deg to the shear plane", setup.bedding_deg);
  char lattice[64];
  if (r.random_block_lattice)
    std::snprintf(lattice, sizeof lattice, "each with its own lattice turned at random");
  else
    std::snprintf(lattice, sizeof lattice, "tilt %g deg", r.block_tilt_deg);
  std::printf(
      "keel rubble of %s: blocks %g m (D = %g m), %s, porosity %g, freeze bonds %s; direct shear of a "
      "%d x %d x %d block box at %s kPa (%s; the keel's overburden %.3g kPa)%s\n",
      path.c_str(), block, D, lattice, r.porosity,
      r.freeze_bond_strength > 0 ? ("at " + std::to_string(r.freeze_bond_strength) + " of the ice's strength" +
                                    (r.freeze_settled ? ", formed after each test's consolidation" : ", as built"))
                                       .c_str()
                                 : "none",
      setup.blocks_long, setup.blocks_wide, setup.blocks_high, stresses.c_str(),
      normal_kpa.empty() ? "about the keel's overburden" : "--normal-stresses", overburden / 1e3, bedding);
  std::fflush(stdout);  // the first test's line comes minutes later
  const Backend b = parse_backend(backend);
  // One specimen a seed (the ridge's seed, then seed + 1, ...): blocks, turns and removals
  // differ, the rubble's description does not.
  // Every specimen is built before the first is sheared, so that an impossible one (turned
  // blocks that leave more voids than asked) stops the command at once.
  std::vector<KeelSpecimen> built;
  for (int n = 0; n < specimens; ++n) {
    RidgeSpec rs = r;
    rs.seed = r.seed + static_cast<std::uint64_t>(n);
    try {
      built.push_back(keel_specimen(D, rs, block, phi_l, setup));
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "icedem calibrate: %s: specimen %d (seed %llu): %s\n", path.c_str(), n + 1,
                   static_cast<unsigned long long>(rs.seed), e.what());
      return 2;
    }
  }
  std::vector<KeelStrength> runs;
  nlohmann::json specimens_json = nlohmann::json::array();
  // Every specimen sheared (and compressed, with the round trip): runs and specimens_json.
  auto shear_all = [&] {
    runs.clear();
    specimens_json = nlohmann::json::array();
    for (int n = 0; n < specimens; ++n) {
      RidgeSpec rs = r;
      rs.seed = r.seed + static_cast<std::uint64_t>(n);
      curve_specimen = n;
      KeelStrength k;
      try {
        k = keel_direct_shear(d.ice, D, built[static_cast<std::size_t>(n)], b, setup);
      } catch (const std::invalid_argument& e) {  // a specimen that cannot be tested, named (exit 2)
        throw std::invalid_argument("calibrate: " + path + ": specimen " + std::to_string(n + 1) + " (seed " +
                                    std::to_string(rs.seed) + "): " + e.what());
      }
      std::printf(
          "specimen %d (seed %llu): box %.2f x %.2f x %.2f m, %d particles in %d blocks, porosity %.3f, %d freeze "
          "bonds\n",
          n + 1, static_cast<unsigned long long>(rs.seed), k.box_length, k.box_width, k.box_height, k.particles,
          k.blocks, k.porosity, k.freeze_bonds);
      std::printf("%14s %14s %14s %16s %14s %18s %22s %14s %12s %14s %14s %14s\n", "sigma_n kPa", "tau_peak kPa",
                  "drag off kPa", "travel at peak m", "dilation m", "consolidation m", "porosity consolidated",
                  "settled bonds", "plane bonds", "plane c kPa", "dy/dx at peak", "Taylor deg");
      nlohmann::json pts = nlohmann::json::array();
      // A NaN (a rate with too few readings) is null in the JSON.
      auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
      for (const ShearPoint& q : k.points) {
        const double taylor = taylor_friction_angle_deg(q.peak_shear, q.normal_stress, q.dilation_rate);
        std::printf("%14.3f %14.3f %14.3f %16.4f %14.4f %18.4f %22.3f %14d %12d %14.3f %14.4f %14.1f\n",
                    q.normal_stress / 1e3, q.peak_shear / 1e3, q.peak_drag_shear / 1e3, q.travel_at_peak, q.dilation,
                    q.consolidation, q.porosity_consolidated, q.settled_freeze_bonds, q.plane_freeze_bonds,
                    q.plane_bond_cohesion / 1e3, q.dilation_rate, taylor);
        pts.push_back({{"normal_stress_pa", q.normal_stress},
                       {"dilation_rate_at_peak", num(q.dilation_rate)},
                       {"taylor_friction_angle_deg", num(taylor)},
                       {"peak_shear_pa", q.peak_shear},
                       {"peak_drag_shear_pa", q.peak_drag_shear},
                       {"travel_at_peak_m", q.travel_at_peak},
                       {"dilation_m", q.dilation},
                       {"consolidation_m", q.consolidation},
                       {"porosity_consolidated", q.porosity_consolidated},
                       {"settled_freeze_bonds", q.settled_freeze_bonds},
                       {"plane_freeze_bonds", q.plane_freeze_bonds},
                       {"plane_bond_cohesion_pa", q.plane_bond_cohesion}});
      }
      std::printf("  fit: c = %.3g kPa, phi = %.1f deg\n", k.cohesion / 1e3, k.friction_angle_deg);
      if (k.plane_bond_cohesion > 0)
        std::printf("  freeze bonds across the plane: c = %.3g kPa if all broke at once in shear (fit / bonds %.2f)\n",
                    k.plane_bond_cohesion / 1e3, k.cohesion / k.plane_bond_cohesion);
      std::fflush(stdout);  // the specimen's table stays in the log of a run stopped later
      nlohmann::json trip = nlohmann::json::array();
      if (round_trip) {
        // The same specimen compressed in plane strain: a second test of another path, read
        // through the shear fit's Mohr-Coulomb line (docs/calibration.md, "the round trip").
        BiaxialSetup bx;
        bx.peak_rate_strain = rate_window * kPeakRateStrain;
        bx.confining_stresses = {0.5 * overburden, 2.0 * overburden};
        bx.progress = [](std::size_t t, std::size_t n, const BiaxialPoint& q, double wall) {
          std::printf(
              "  compression %zu of %zu: consolidated by %.3f m, sigma_3 %.3g kPa, peak sigma_1 %.3g kPa at strain "
              "%.3f "
              "(%.0f s)\n",
              t + 1, n, q.consolidation, q.confining_stress / 1e3, q.peak_axial_stress / 1e3, q.strain_at_peak, wall);
          std::fflush(stdout);
        };
        const KeelBiaxial kb = keel_biaxial(d.ice, D, built[static_cast<std::size_t>(n)], b, bx);
        // The shear tests' secant angle atan(tau / sigma) at a normal stress: linear between the
        // tests, the nearest test's beyond them.
        std::vector<ShearPoint> by_sigma = k.points;
        std::sort(by_sigma.begin(), by_sigma.end(),
                  [](const ShearPoint& a, const ShearPoint& c) { return a.normal_stress < c.normal_stress; });
        auto shear_secant = [&](double sn) {
          auto ratio = [](const ShearPoint& q) { return q.peak_shear / q.normal_stress; };
          double t = ratio(sn <= by_sigma.front().normal_stress ? by_sigma.front() : by_sigma.back());
          for (std::size_t i = 1; i < by_sigma.size(); ++i)
            if (sn >= by_sigma[i - 1].normal_stress && sn <= by_sigma[i].normal_stress) {
              const double w =
                  (sn - by_sigma[i - 1].normal_stress) / (by_sigma[i].normal_stress - by_sigma[i - 1].normal_stress);
              t = (1 - w) * ratio(by_sigma[i - 1]) + w * ratio(by_sigma[i]);
            }
          return std::atan(t) * 180.0 / M_PI;
        };
        for (const BiaxialPoint& q : kb.points) {
          const double predicted = mohr_coulomb_major_stress(k.cohesion, k.friction_angle_deg, q.confining_stress);
          const double phi_c = secant_friction_angle_deg(q.peak_axial_stress, q.confining_stress);
          const double sn = failure_plane_normal_stress(q.peak_axial_stress, q.confining_stress);
          const bool inside = sn >= by_sigma.front().normal_stress && sn <= by_sigma.back().normal_stress;
          const double phi_s = shear_secant(sn);
          const double rowe = rowe_friction_angle_deg(q.peak_axial_stress, q.confining_stress, q.dilatancy);
          std::printf(
              "  round trip: sigma_3 %.3g kPa: sigma_1 %.3g kPa measured, %.3g kPa from the shear fit (ratio %.2f); "
              "cohesionless: %.1f deg on its failure plane at sigma_n %.3g kPa, the shear tests' atan(tau / sigma) "
              "%.1f deg there%s; dilatancy D %.3f at the peak, Rowe's angle %.1f deg\n",
              q.confining_stress / 1e3, q.peak_axial_stress / 1e3, predicted / 1e3, q.peak_axial_stress / predicted,
              phi_c, sn / 1e3, phi_s, inside ? "" : " (the nearest test's: outside their stresses)", q.dilatancy, rowe);
          trip.push_back({{"confining_stress_pa", q.confining_stress},
                          {"dilatancy_at_peak", num(q.dilatancy)},
                          {"rowe_friction_angle_deg", num(rowe)},
                          {"peak_axial_stress_pa", q.peak_axial_stress},
                          {"strain_at_peak", q.strain_at_peak},
                          {"consolidation_m", q.consolidation},
                          {"consolidated_confining_stress_pa", q.consolidated_confining_stress},
                          {"settled_freeze_bonds", q.settled_freeze_bonds},
                          {"predicted_by_shear_fit_pa", predicted},
                          {"secant_friction_angle_deg", phi_c},
                          {"failure_plane_normal_stress_pa", sn},
                          {"shear_secant_friction_angle_deg", phi_s},
                          {"within_shear_stresses", inside}});
        }
        std::printf("  compression fit: c = %.3g kPa, phi = %.1f deg\n", kb.cohesion / 1e3, kb.friction_angle_deg);
        std::fflush(stdout);
      }
      specimens_json.push_back({{"seed", rs.seed},
                                {"particles", k.particles},
                                {"blocks", k.blocks},
                                {"porosity", k.porosity},
                                {"freeze_bonds", k.freeze_bonds},
                                {"points", pts},
                                {"cohesion_pa", k.cohesion},
                                {"plane_bond_cohesion_pa", k.plane_bond_cohesion},
                                {"friction_angle_deg", k.friction_angle_deg},
                                {"plane_strain_compression", trip}});
      runs.push_back(k);
    }
  };
  // Mean, standard deviation and 95% interval (Student's t) of c and phi over the specimens.
  auto spread = [&](auto of) {
    double m = 0, v = 0;
    for (const KeelStrength& k : runs) m += of(k);
    m /= static_cast<double>(runs.size());
    for (const KeelStrength& k : runs) v += (of(k) - m) * (of(k) - m);
    const double sd = runs.size() > 1 ? std::sqrt(v / static_cast<double>(runs.size() - 1)) : 0.0;
    const double half =
        runs.size() > 1 ? student_t975(static_cast<int>(runs.size()) - 1) * sd / std::sqrt(double(runs.size())) : 0.0;
    return std::array<double, 3>{m, sd, half};
  };
  ShareSolve solve;
  const double c_target = d.ridge.keel_cohesion;
  if (solve_share) {
    // The freeze share for the scene's keel_cohesion: each trial freezes every specimen at
    // its share after the consolidation and fits them all (sim/calibration, solve_freeze_share).
    const double start = r.freeze_bond_strength > 0 ? r.freeze_bond_strength : 0.1;
    solve = solve_freeze_share(
        [&](double share) {
          std::printf("freeze share %.4g:\n", share);
          for (KeelSpecimen& k : built) k.freeze_strength = share;
          shear_all();
          double m = 0;
          for (const KeelStrength& k : runs) m += k.cohesion;
          m /= static_cast<double>(runs.size());
          std::printf("freeze share %.4g: c = %.3g kPa over %d specimen%s (target %.3g kPa)\n", share, m / 1e3,
                      specimens, specimens == 1 ? "" : "s", c_target / 1e3);
          std::fflush(stdout);
          return m;
        },
        c_target, start, kKeelCohesionTolerance, kKeelCohesionRelTolerance, max_trials);
  } else {
    shear_all();
  }
  const auto c = spread([](const KeelStrength& k) { return k.cohesion; });
  const auto phi = spread([](const KeelStrength& k) { return k.friction_angle_deg; });
  const double phi_target = d.ridge.keel_friction_angle_deg;
  const bool c_ok = std::abs(c[0] - c_target) <= std::max(kKeelCohesionTolerance, kKeelCohesionRelTolerance * c_target);
  const bool phi_ok = std::abs(phi[0] - phi_target) <= 3.0;
  std::printf(
      "Mohr-Coulomb fit over %d specimen%s: c = %.3g kPa (std %.2g, 95%% interval +-%.2g; scene's keel_cohesion %.3g "
      "kPa: %s), phi = %.1f deg (std %.1f, 95%% interval +-%.1f; scene's keel_friction_angle_deg %.1f: %s)\n",
      specimens, specimens == 1 ? "" : "s", c[0] / 1e3, c[1] / 1e3, c[2] / 1e3, c_target / 1e3,
      c_ok ? "within 20% or 2 kPa" : "outside 20% or 2 kPa", phi[0], phi[1], phi[2], phi_target,
      phi_ok ? "within 3 deg" : "outside 3 deg");
  const auto plane = spread([](const KeelStrength& k) { return k.plane_bond_cohesion; });
  if (plane[0] > 0)
    std::printf(
        "freeze bonds across the plane over %d specimen%s: c = %.3g kPa if all broke at once in shear (std %.2g, 95%% "
        "interval +-%.2g); the fit's c is %.2f of it\n",
        specimens, specimens == 1 ? "" : "s", plane[0] / 1e3, plane[1] / 1e3, plane[2] / 1e3, c[0] / plane[0]);
  nlohmann::json trials = nlohmann::json::array();
  if (solve_share) {
    for (const ShareTrial& q : solve.trials)
      trials.push_back({{"freeze_bond_strength", q.share}, {"cohesion_pa", q.cohesion}});
    if (solve.converged)
      std::printf(
          "freeze share solved in %zu trial%s: put it in the scene's [ridge] table\n[ridge]\nfreeze = "
          "\"settled\"\nfreeze_bond_strength = %.4g\n",
          solve.trials.size(), solve.trials.size() == 1 ? "" : "s", solve.trials.back().share);
    else
      std::printf("freeze share not solved in %zu trials (last %.4g: c = %.3g kPa)\n", solve.trials.size(),
                  solve.trials.back().share, solve.trials.back().cohesion / 1e3);
  }
  if (!json.empty()) {
    const KeelStrength& k = runs.front();
    const nlohmann::json j{
        {"icedem_calibration", 1},
        {"test", "keel_direct_shear"},
        {"scene", path},
        {"backend", b == Backend::kCuda ? "cuda" : "cpu"},
        {"particle_diameter_m", D},
        {"block_size_m", block},
        {"block_tilt_deg", r.block_tilt_deg},
        {"block_lattice", r.random_block_lattice ? "random" : "aligned"},
        {"porosity_asked", r.porosity},
        {"freeze_bond_strength", solve_share ? solve.trials.back().share : r.freeze_bond_strength},
        {"freeze_share_trials", trials},
        {"freeze_gap_m", r.freeze_gap},
        {"freeze", r.freeze_settled ? "settled" : "as_built"},
        {"ice_friction", d.ice.friction},
        {"box_m", {k.box_length, k.box_width, k.box_height}},
        {"box_blocks", box},
        {"bedding_deg", setup.bedding_deg},
        {"normal_stresses_asked_pa", setup.normal_stresses},
        {"peak_rate_windows",
         {{"shear_travel_m", setup.peak_rate_travel}, {"compression_strain", rate_window * kPeakRateStrain}}},
        {"specimens", specimens_json},
        {"cohesion_pa", {{"mean", c[0]}, {"std", c[1]}, {"ci95_half", c[2]}}},
        {"friction_angle_deg", {{"mean", phi[0]}, {"std", phi[1]}, {"ci95_half", phi[2]}}},
        {"plane_bond_cohesion_pa", {{"mean", plane[0]}, {"std", plane[1]}, {"ci95_half", plane[2]}}},
        {"targets", {{"keel_cohesion_pa", c_target}, {"keel_friction_angle_deg", phi_target}}},
        {"within_tolerance", c_ok && phi_ok}};
    io::write_file_atomic(json, j.dump(2) + "\n");
    std::printf("keel calibration written to %s\n", json.c_str());
  }
  return c_ok && phi_ok ? 0 : 1;
}

}  // namespace icedem::app
