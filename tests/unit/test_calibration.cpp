// Claims about the virtual laboratory (docs/calibration.md):
// - a stronger bond gives a proportionally stronger specimen;
// - the beam lies on true simple supports: its elastic mid-span stiffness P / delta equals
//   48 E I / L^3 within 5%, with E from a separate unconfined compression test and I the
//   lattice's own (layers lumped at their heights, plus each particle line's bonds bending
//   about their own axis); a clamped or rotation-resisting support would be stiffer (up to
//   4x at the same span);
// - the compression specimen is unconfined: its lateral faces move out as it shortens
//   (Poisson's ratio measured above 0.05; a confined block's faces would not move);
// - every scene's bond strength factors are those of its stored calibration in
//   docs/validation/ (same resolution, same targets);
// - every kept ensemble (docs/validation/ensembles/) ran on the factors of a stored
//   calibration of its own ice, a named what-if at its stated scale of the bond strengths;
// - the keel rubble's direct shear box holds the asked normal stress with its servo platen
//   (mean over the travel within 15%), the rubble dilates as it shears (the platen rises),
//   and freeze bonds at the ice's strength make the same rubble carry more
//   shear than without them (the cohesion they add); a specimen its consolidation pressed
//   against the walls is sheared (the rebuilt box keeps those contacts);
// - the plane-strain compression of the same rubble: Mohr-Coulomb's sigma_1 against hand
//   values, its fitted line recovering the c and phi a set of points was made from, and on
//   rubble: the platen carries more than the confining stress, freeze bonds at the ice's
//   strength raise the peak, and the servo wall holds the confining stress within 15% as
//   the rubble consolidates;
// - with random block lattices, the shear box's specimen has no layers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "sim/calibration/calibration.h"
#include "sim/scene/scene_toml.h"

using namespace icedem;

namespace {
IceMaterial ice() {
  IceMaterial m;
  m.density = 930;
  m.flexural_strength = 0.85e6;
  m.compressive_strength = 2.0e6;
  return m;
}
// ridge-small's ice and rubble in a small shear box (6 x 3 x 4 blocks of 0.5 m, D = 0.25 m).
IceMaterial ridge_small_ice() {
  IceMaterial m = ice();
  m.tensile_factor = 1.1232, m.shear_factor = 0.8104, m.compressive_factor = 1.6208;  // ridge-small's
  return m;
}
ShearBoxSetup small_box() {
  ShearBoxSetup box;
  box.blocks_long = 6, box.blocks_wide = 3, box.blocks_high = 4;
  return box;
}
// The small box at 4 and 12 kPa, sheared fast and briefly (0.1 m/s over 5% of its length).
ShearBoxSetup quick_box() {
  ShearBoxSetup box = small_box();
  box.normal_stresses = {4e3, 12e3};
  box.speed = 0.1;
  box.travel_fraction = 0.05;
  return box;
}
constexpr double kLatticeFraction = 1.2247;  // the plate model's lattice at h = 0.5 m, D = 0.25 m
// Blocks turned by up to 10 deg at porosity 0.4, freeze bonds at the ice's strength.
RidgeSpec turned_frozen_rubble() {
  RidgeSpec r;
  r.porosity = 0.4;
  r.block_tilt_deg = 10;
  r.freeze_bond_strength = 1.0;
  return r;
}
}  // namespace

TEST(Calibration, SpecimenStrengthScalesWithBondStrength) {
  IceMaterial m = ice();
  const SpecimenResult a = three_point_bending(m, 0.25, 0.5, Backend::kCpu);
  m.tensile_factor = 2.0;
  const SpecimenResult b = three_point_bending(m, 0.25, 0.5, Backend::kCpu);
  ASSERT_GT(a.strength, 0);
  EXPECT_NEAR(b.strength / a.strength, 2.0, 0.3) << a.strength << " -> " << b.strength;
  EXPECT_GT(a.modulus, 0.2e9);
  EXPECT_LT(a.modulus, 5e9);
}

TEST(Calibration, SimplySupportedBeamBendsAsEulerBernoulli) {
  const double D = 0.25, h = 1.0;  // four layers
  IceMaterial m = ice();
  const SpecimenResult c = uniaxial_compression(m, D, h, Backend::kCpu);
  const double E = c.stiffness * c.span / c.section.area;  // the lattice's modulus
  BendingSetup setup;
  setup.span_over_thickness = 16.0;  // shear deflection ~1% at this slenderness
  setup.elastic_only = 0.6;
  const SpecimenResult b = three_point_bending(m, D, h, Backend::kCpu, setup);
  const double R = 0.5 * D, bond_bending = m.youngs_modulus * M_PI * std::pow(R, 4) / 4.0;
  const double EI = E * b.section.inertia + b.section.columns * bond_bending;
  const double L = b.span, predicted = 48.0 * EI / (L * L * L);
  EXPECT_NEAR(b.stiffness / predicted, 1.0, 0.05)
      << "P/delta " << b.stiffness << " N/m, 48 E I / L^3 " << predicted << " N/m, E " << E;
}

TEST(Calibration, UnconfinedSpecimenExpandsSideways) {
  const SpecimenResult c = uniaxial_compression(ice(), 0.25, 0.5, Backend::kCpu);
  EXPECT_GT(c.strength, 0.5e6);
  EXPECT_NEAR(c.modulus / 1.0e9, 1.0, 0.5) << "about the bond modulus";
  EXPECT_GT(c.poisson, 0.05) << "the lateral faces did not move out";
  EXPECT_LT(c.poisson, 0.5);
}

TEST(Calibration, EveryScenesFactorsAreItsStoredCalibration) {
  namespace fs = std::filesystem;
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(ICEDEM_SOURCE_DIR "/scenes")) {
    if (entry.path().extension() != ".toml") continue;
    const std::string name = entry.path().stem().string();
    SCOPED_TRACE(name);
    const scene::SceneDesc d = scene::load_scene(entry.path().string());
    const fs::path stored = fs::path(ICEDEM_SOURCE_DIR) / "docs/validation" / ("calibration-" + name + ".json");
    ASSERT_TRUE(fs::exists(stored)) << stored << ": run icedem calibrate scenes/" << name << ".toml --json " << stored;
    std::ifstream f(stored);
    const nlohmann::json j = nlohmann::json::parse(f);
    ASSERT_TRUE(j.at("converged").get<bool>());
    EXPECT_DOUBLE_EQ(j.at("particle_diameter_m").get<double>(), d.sheet.spec.diameter);
    EXPECT_DOUBLE_EQ(j.at("thickness_m").get<double>(), d.sheet.spec.thickness);
    const auto& t = j.at("targets");
    EXPECT_DOUBLE_EQ(t.at("flexural_strength_pa").get<double>(), d.ice.flexural_strength);
    EXPECT_DOUBLE_EQ(t.at("compressive_strength_pa").get<double>(), d.ice.compressive_strength);
    EXPECT_DOUBLE_EQ(t.at("youngs_modulus_pa").get<double>(), d.ice.youngs_modulus);
    EXPECT_DOUBLE_EQ(t.at("bond_damping_ratio").get<double>(), d.ice.bond_damping_ratio);
    ASSERT_TRUE(t.contains("crushing_factor")) << stored << ": made before the contacts' crushing limit";
    EXPECT_DOUBLE_EQ(t.at("crushing_factor").get<double>(), d.ice.crushing_factor);
    const auto& k = j.at("factors");
    // The scene holds the factors as printed (4 decimals).
    EXPECT_NEAR(k.at("tensile_factor").get<double>(), d.ice.tensile_factor, 5e-5);
    EXPECT_NEAR(k.at("shear_factor").get<double>(), d.ice.shear_factor, 5e-5);
    EXPECT_NEAR(k.at("compressive_factor").get<double>(), d.ice.compressive_factor, 5e-5);
    ++checked;
  }
  EXPECT_GE(checked, 6);
}

// Every kept ensemble (docs/validation/ensembles/, the results docs/validation.md reports) ran
// on the factors of a stored calibration of its own ice: the same particle size, thickness and
// every material value the virtual tests take (strengths, modulus, friction, damping, crushing
// limit, ...), so no sensitivity ensemble took factors calibrated for another ice. A what-if
// that scales the bond strengths on purpose is named here with its scale and checked against
// the calibration of its ice at that scale.
TEST(Calibration, EveryKeptEnsembleRanOnTheFactorsCalibratedForItsIce) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(ICEDEM_SOURCE_DIR) / "docs/validation";
  struct WhatIf {
    const char* ensemble;
    double tension_and_shear_scale;  // the compressive factor (the crushing limit) kept
  };
  const WhatIf what_ifs[] = {{"cone-small-6s-cpu-bond-strength-x1.667", 1.667}};
  std::vector<nlohmann::json> calibrations;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("calibration-", 0) != 0 || e.path().extension() != ".json") continue;
    std::ifstream f(e.path());
    nlohmann::json j = nlohmann::json::parse(f);
    if (!j.value("converged", false)) continue;
    j["file"] = n;
    calibrations.push_back(std::move(j));
  }
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(dir / "ensembles")) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    SCOPED_TRACE(name);
    const fs::path resolved = entry.path() / "resolved.toml";
    ASSERT_TRUE(fs::exists(resolved)) << resolved;
    const scene::SceneDesc d = scene::load_scene(resolved.string());
    const IceMaterial& m = d.ice;
    const nlohmann::json* match = nullptr;
    for (const nlohmann::json& c : calibrations) {
      const auto& t = c.at("targets");
      if (!t.contains("crushing_factor")) continue;  // made before the contacts' crushing limit
      if (c.at("particle_diameter_m").get<double>() == d.sheet.spec.diameter &&
          c.at("thickness_m").get<double>() == d.sheet.spec.thickness &&
          t.at("flexural_strength_pa").get<double>() == m.flexural_strength &&
          t.at("compressive_strength_pa").get<double>() == m.compressive_strength &&
          t.at("youngs_modulus_pa").get<double>() == m.youngs_modulus && t.at("poisson").get<double>() == m.poisson &&
          t.at("bond_radius_ratio").get<double>() == m.bond_radius_ratio &&
          t.at("softening_ratio").get<double>() == m.softening_ratio &&
          t.at("bond_damping_ratio").get<double>() == m.bond_damping_ratio &&
          t.at("crushing_factor").get<double>() == m.crushing_factor &&
          t.at("restitution").get<double>() == m.restitution && t.at("friction").get<double>() == m.friction &&
          t.at("density").get<double>() == m.density)
        match = &c;
    }
    ASSERT_NE(match, nullptr) << "no stored calibration of this ensemble's ice (D " << d.sheet.spec.diameter << " m, h "
                              << d.sheet.spec.thickness << " m, friction " << m.friction << ", crushing factor "
                              << m.crushing_factor << ", E_b " << m.youngs_modulus
                              << " Pa): run icedem calibrate with its --set values and keep the JSON in " << dir;
    SCOPED_TRACE(match->at("file").get<std::string>());
    double scale = 1.0;
    for (const WhatIf& w : what_ifs)
      if (name == w.ensemble) scale = w.tension_and_shear_scale;
    const auto& k = match->at("factors");
    // Factors as printed (4 decimals), scaled by the what-if's stated ratio.
    const double tol = scale == 1.0 ? 5e-5 : 1e-3;
    EXPECT_NEAR(m.tensile_factor, scale * k.at("tensile_factor").get<double>(), tol);
    EXPECT_NEAR(m.shear_factor, scale * k.at("shear_factor").get<double>(), tol);
    EXPECT_NEAR(m.compressive_factor, k.at("compressive_factor").get<double>(), 5e-5);
    ++checked;
  }
  EXPECT_GE(checked, 16);
}

// The stored single-leg studies (docs/validation.md) link each thickness and flexural strength
// to its factors: every case's factors are those of the stored calibration at its value (the
// scene's own at the scene's value), so no case ran on factors calibrated for another ice.
TEST(Calibration, EveryStudyCaseTakesTheFactorsCalibratedForItsValue) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(ICEDEM_SOURCE_DIR) / "docs/validation";
  const auto read = [](const fs::path& p) {
    std::ifstream f(p);
    return nlohmann::json::parse(f);
  };
  struct Study {
    const char* file;
    const char* key;
    const char* json_key;  // the calibration JSON's field for the varied value
  };
  int checked = 0;
  for (const Study& st :
       {Study{"quickstart-study-thickness-3x6s-cpu.study.json", "sheet.thickness", "thickness_m"},
        Study{"quickstart-study-strength-3x6s-cpu.study.json", "ice.flexural_strength", "flexural_strength_pa"},
        // truss-leg-small: the same ice and resolution, so the quickstart's calibrations.
        Study{"truss-leg-small-study-thickness-3x6s-cpu.study.json", "sheet.thickness", "thickness_m"},
        Study{"truss-leg-small-study-strength-3x6s-cpu.study.json", "ice.flexural_strength", "flexural_strength_pa"},
        // The full-size study (truss-leg, cylinder-leg): the quickstart's ice (Table 3, D = 0.25 m),
        // so its calibrations (the scenes' own JSON files hold the same factors).
        Study{"truss-leg-study-thickness-3x10s-h200.study.json", "sheet.thickness", "thickness_m"},
        Study{"truss-leg-study-strength-3x10s-h200.study.json", "ice.flexural_strength", "flexural_strength_pa"},
        Study{"cylinder-leg-study-thickness-3x10s-h200.study.json", "sheet.thickness", "thickness_m"},
        Study{"cylinder-leg-study-strength-3x10s-h100.study.json", "ice.flexural_strength", "flexural_strength_pa"}}) {
    SCOPED_TRACE(st.file);
    const nlohmann::json study = read(dir / st.file);
    for (const auto& c : study.at("cases")) {
      const double value = c.at("values").at(st.key).get<double>();
      // The calibration whose varied value is this case's.
      nlohmann::json match;
      for (const auto& e : fs::directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        if (n.rfind("calibration-quickstart", 0) != 0) continue;
        const nlohmann::json cal = read(e.path());
        const double v = std::string(st.json_key) == "thickness_m" ? cal.at("thickness_m").get<double>()
                                                                   : cal.at("targets").at(st.json_key).get<double>();
        const bool other_same = std::string(st.json_key) == "thickness_m"
                                    ? cal.at("targets").at("flexural_strength_pa").get<double>() == 0.85e6
                                    : cal.at("thickness_m").get<double>() == 0.5;
        if (v == value && other_same) match = cal;
      }
      ASSERT_FALSE(match.is_null()) << "no stored calibration-quickstart*.json at " << st.key << " = " << value;
      ASSERT_TRUE(match.at("converged").get<bool>());
      for (const char* f : {"tensile_factor", "shear_factor", "compressive_factor"})
        EXPECT_NEAR(c.at("values").at(std::string("ice.") + f).get<double>(), match.at("factors").at(f).get<double>(),
                    5e-5)
            << st.key << " = " << value << ": " << f;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 24);
}

TEST(KeelShear, ServoHoldsTheNormalStressAndFreezeBondsAddStrength) {
  const IceMaterial m = ridge_small_ice();
  RidgeSpec r;
  r.porosity = 0.3;
  ShearBoxSetup box = quick_box();
  const double phi = kLatticeFraction;
  const KeelStrength loose = keel_direct_shear(m, 0.25, r, 0.5, phi, Backend::kCpu, box);
  r.freeze_bond_strength = 1.0;
  const KeelStrength frozen = keel_direct_shear(m, 0.25, r, 0.5, phi, Backend::kCpu, box);
  ASSERT_EQ(loose.points.size(), 2u);
  EXPECT_EQ(loose.freeze_bonds, 0);
  EXPECT_GT(frozen.freeze_bonds, 100);
  EXPECT_EQ(loose.particles, frozen.particles);  // the same rubble
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(loose.points[k].mean_normal_stress / box.normal_stresses[k], 1.0, 0.15) << k;
    EXPECT_GT(loose.points[k].peak_shear, 0.0);
    EXPECT_GT(frozen.points[k].peak_shear, loose.points[k].peak_shear)
        << "freeze bonds did not strengthen the rubble at " << box.normal_stresses[k] << " Pa";
  }
  // Dense rubble dilates as it shears: the platen rises from where the consolidation left it.
  for (const auto& q : loose.points) EXPECT_GT(q.dilation, 0.0);
  // The rate at the peak has its readings (the test's travel is many windows long).
  for (const auto& q : loose.points) EXPECT_TRUE(std::isfinite(q.dilation_rate)) << "no dilation rate at the peak";
}

// The shear curves (icedem calibrate --curve): every reading of each test, whose largest
// shear stress is the test's peak at its normal stress and travel; the shear stress is the
// upper half's push less the lab damping's drag on the rubble above the plane, over the shared
// area; and the rubble, sheared slowly between frictionless walls with no water, is
// quasi-static along the travel: the fixtures' x forces and the damping's drag on all the
// rubble add up to under 0.6% of the upper half's push (0.2-0.3% here; the fixtures alone,
// 1.0-1.1%). The drag is a shear stress independent of the normal stress, which the fit
// would read as cohesion if the walls' push were taken for the plane's shear.
TEST(KeelShear, CurveReadingsHoldThePeakAndTheFixturesBalance) {
  const IceMaterial m = ridge_small_ice();
  RidgeSpec r;
  r.porosity = 0.3;
  ShearBoxSetup box = quick_box();
  std::vector<ShearCurveRow> rows;
  box.curve = [&](const ShearCurveRow& q) { rows.push_back(q); };
  const KeelStrength k = keel_direct_shear(m, 0.25, r, 0.5, kLatticeFraction, Backend::kCpu, box);
  ASSERT_EQ(k.points.size(), 2u);
  for (std::size_t t = 0; t < 2; ++t) {
    SCOPED_TRACE(t);
    std::vector<ShearCurveRow> c;
    for (const auto& q : rows)
      if (q.test == t) c.push_back(q);
    ASSERT_GT(c.size(), 10u);
    const auto peak = std::max_element(c.begin(), c.end(),
                                       [](const auto& a, const auto& b) { return a.shear_stress < b.shear_stress; });
    EXPECT_DOUBLE_EQ(peak->shear_stress, k.points[t].peak_shear);
    EXPECT_DOUBLE_EQ(peak->normal_stress, k.points[t].normal_stress);
    EXPECT_DOUBLE_EQ(peak->travel, k.points[t].travel_at_peak);
    double sum = 0, sum_fixtures = 0, pushed = 0, drag = 0;
    int n = 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (i > 0) {
        EXPECT_GT(c[i].travel, c[i - 1].travel);
      }
      const double area = k.box_width * (k.box_length - c[i].travel);
      EXPECT_NEAR((-c[i].upper_half.x - c[i].upper_drag) / area, c[i].shear_stress,
                  1e-9 * std::abs(c[i].shear_stress) + 1e-9);
      if (c[i].travel < 0.2 * c.back().travel) continue;  // past the start's acceleration
      sum_fixtures += c[i].lower_half.x + c[i].upper_half.x + c[i].platen.x;
      sum += c[i].lower_half.x + c[i].upper_half.x + c[i].platen.x + c[i].total_drag;
      pushed += std::abs(c[i].upper_half.x);
      drag += c[i].upper_drag;
      ++n;
    }
    ASSERT_GT(n, 5);
    std::printf(
        "test %zu: mean x force on the fixtures %.3g N, with the damping's drag %.3g N, against the upper half's "
        "%.3g N; drag above the plane %.3g N\n",
        t, sum_fixtures / n, sum / n, pushed / n, drag / n);
    EXPECT_LT(std::abs(sum), 0.006 * pushed) << "the fixtures' x forces and the damping's drag do not balance";
    // The upper half's rubble moves with its walls, the lower half's only in the shear band:
    // most of the drag is the upper half's (about two thirds in this box of two blocks a half).
    double all = 0;
    for (const auto& q : c)
      if (q.travel >= 0.2 * c.back().travel) all += q.total_drag;
    EXPECT_GT(drag, 0.5 * all);
    EXPECT_LT(drag, 1.05 * all);
  }
}

TEST(KeelCompression, MohrCoulombLineAndPlaneStrainPeaks) {
  // K_p = tan^2(45 + phi/2): phi = 30 deg gives 3, so sigma_1 = 3 sigma_3 + 2 sqrt(3) c.
  EXPECT_NEAR(mohr_coulomb_major_stress(0.0, 30.0, 4e3), 12e3, 1e-6);
  EXPECT_NEAR(mohr_coulomb_major_stress(10e3, 30.0, 4e3), 12e3 + 2.0 * std::sqrt(3.0) * 10e3, 1e-6);
  EXPECT_NEAR(mohr_coulomb_major_stress(10e3, 0.0, 4e3), 24e3, 1e-6);  // K_p = 1: sigma_1 = sigma_3 + 2c
  // The cohesionless reading: sigma_1 = 3 sigma_3 is phi_s = 30 deg (sin = 1/2), and the circle
  // (centre 2 sigma_3, radius sigma_3) touches tau = sigma tan(30 deg) at sigma = 1.5 sigma_3.
  EXPECT_NEAR(secant_friction_angle_deg(12e3, 4e3), 30.0, 1e-9);
  EXPECT_NEAR(failure_plane_normal_stress(12e3, 4e3), 6e3, 1e-6);
  // The fit recovers the material its points were made from.
  KeelBiaxial made;
  for (double s3 : {2e3, 5e3, 11e3}) made.points.push_back({s3, mohr_coulomb_major_stress(7e3, 38.0, s3), 0.01, 0, s3});
  fit_compression_line(made);
  EXPECT_NEAR(made.cohesion, 7e3, 1e-6);
  EXPECT_NEAR(made.friction_angle_deg, 38.0, 1e-9);
  // Stress-dilatancy. Taylor: tau / sigma = 1.2 with the platen rising 0.2 m a metre leaves
  // tan(phi) = 1, 45 deg. Rowe: sigma_1 = 3 sigma_3 at constant volume (D = 1) is 30 deg, as
  // the cohesionless reading; dilating at D = 1.5 it leaves K = 2, 2 atan(sqrt 2) - 90 =
  // 19.47 deg; a D of 0 (no lateral strain) has no angle.
  EXPECT_NEAR(taylor_friction_angle_deg(1.2e3, 1e3, 0.2), 45.0, 1e-9);
  EXPECT_NEAR(taylor_friction_angle_deg(1.0e3, 1e3, 0.0), 45.0, 1e-9);
  EXPECT_NEAR(rowe_friction_angle_deg(12e3, 4e3, 1.0), 30.0, 1e-9);
  EXPECT_NEAR(rowe_friction_angle_deg(12e3, 4e3, 1.5), 2.0 * std::atan(std::sqrt(2.0)) * 180.0 / M_PI - 90.0, 1e-9);
  EXPECT_NEAR(rowe_friction_angle_deg(12e3, 4e3, 1.5), 19.47, 0.01);
  EXPECT_TRUE(std::isnan(rowe_friction_angle_deg(12e3, 4e3, 0.0)));
  // The rate at a peak: the slope of the readings within the window only (the one far off
  // does not count), none from fewer than three.
  std::vector<std::array<double, 2>> line;
  for (int i = 0; i <= 10; ++i) line.push_back({0.1 * i, 2.0 * 0.1 * i + 1.0});
  line.push_back({5.0, -40.0});
  EXPECT_NEAR(slope_near(line, 0.5, 0.25), 2.0, 1e-9);
  EXPECT_TRUE(std::isnan(slope_near(line, 0.5, 0.05)));
  KeelBiaxial flat;  // sigma_1 falling with sigma_3: no Mohr-Coulomb material
  flat.points = {{2e3, 50e3, 0, 0, 2e3}, {8e3, 40e3, 0, 0, 8e3}};
  fit_compression_line(flat);
  EXPECT_TRUE(std::isnan(flat.cohesion) && std::isnan(flat.friction_angle_deg));

  const IceMaterial m = ridge_small_ice();
  RidgeSpec r;
  r.porosity = 0.3;
  ShearBoxSetup box = small_box();
  BiaxialSetup bx;
  bx.confining_stresses = {4e3};
  bx.speed = 0.1;
  bx.strain = 0.03;
  const double phi = kLatticeFraction;
  const KeelBiaxial loose = keel_biaxial(m, 0.25, keel_specimen(0.25, r, 0.5, phi, box), Backend::kCpu, bx);
  r.freeze_bond_strength = 1.0;
  const KeelBiaxial frozen = keel_biaxial(m, 0.25, keel_specimen(0.25, r, 0.5, phi, box), Backend::kCpu, bx);
  ASSERT_EQ(loose.points.size(), 1u);
  EXPECT_TRUE(std::isnan(loose.cohesion));  // one point: no line
  for (const KeelBiaxial* k : {&loose, &frozen}) {
    const BiaxialPoint& q = k->points[0];
    EXPECT_GT(q.peak_axial_stress, q.confining_stress) << "the platen carried no more than the confinement";
    EXPECT_GE(q.consolidation, 0.0);
    EXPECT_NEAR(q.consolidated_confining_stress / bx.confining_stresses[0], 1.0, 0.15);
    EXPECT_GT(q.strain_at_peak, 0.0);
    // The wall's strain has readings around the peak, and the rubble does not lose volume
    // faster than the platen squeezes it (D = 0 would be a wall that stood still).
    EXPECT_TRUE(std::isfinite(q.dilatancy)) << "no dilatancy at the peak";
    EXPECT_GT(q.dilatancy, 0.0);
  }
  EXPECT_GT(frozen.points[0].peak_axial_stress, loose.points[0].peak_axial_stress)
      << "freeze bonds did not strengthen the rubble in compression";
}

// A specimen that its consolidation pressed against the walls (overlaps of F / k) is sheared:
// the box rebuilt around it for the shear keeps those contacts instead of refusing them as a
// wall that starts inside the ice (turned rubble with freeze bonds at the ice's strength was
// refused so before 2026-12-18).
TEST(KeelShear, RubblePressedAgainstTheWallsByItsConsolidationIsSheared) {
  RidgeSpec r = turned_frozen_rubble();
  const ShearBoxSetup box = quick_box();
  const KeelStrength k = keel_direct_shear(ridge_small_ice(), 0.25, r, 0.5, kLatticeFraction, Backend::kCpu, box);
  ASSERT_EQ(k.points.size(), 2u);
  EXPECT_GT(k.freeze_bonds, 0);
  for (const ShearPoint& q : k.points) {
    EXPECT_GT(q.consolidation, 0.0) << "turned rubble is loose as built: the platen presses it first";
    EXPECT_GT(q.peak_shear, 0.0);
  }
}

// The fabric turned (ShearBoxSetup::bedding_deg): untilted blocks keep the lattice's layers,
// which lie along the shear plane as built (every z on a layer, D sqrt(2/3) apart) and, turned
// by 90 deg about y, across it (every x on a layer, the heights no longer on a few planes);
// the box closes on the turned lattice, and holds the porosity asked by volume at any angle.
TEST(KeelShear, BeddingTurnsTheLatticeLayersAcrossTheShearPlane) {
  RidgeSpec r;
  r.porosity = 0.4;
  const double D = 0.25, layer = D * std::sqrt(2.0 / 3.0);
  ShearBoxSetup box = small_box();
  const KeelSpecimen flat = keel_specimen(D, r, 0.5, kLatticeFraction, box);
  box.bedding_deg = 90;
  const KeelSpecimen standing = keel_specimen(D, r, 0.5, kLatticeFraction, box);
  // The particles whose coordinate `axis` lies off the planes `spacing` apart from `origin`.
  auto on_grid = [](const KeelSpecimen& k, double physics::Vec3::*axis, double origin, double spacing) {
    int off = 0;
    for (const auto& x : k.state.x) {
      const double u = (x.*axis - origin) / spacing;
      off += std::abs(u - std::round(u)) > 1e-6;
    }
    return off;
  };
  EXPECT_EQ(on_grid(flat, &physics::Vec3::z, flat.lo.z, layer), 0);
  EXPECT_EQ(on_grid(standing, &physics::Vec3::x, standing.lo.x, layer), 0) << "the layers stand across the plane";
  // The heights are now the layers' rows, D / 2 apart, not the layers' planes.
  EXPECT_EQ(on_grid(standing, &physics::Vec3::z, standing.lo.z, 0.5 * D), 0);
  EXPECT_GT(on_grid(standing, &physics::Vec3::z, standing.lo.z, layer), static_cast<int>(standing.state.size()) / 2);
  // The box closes on the turned lattice it cut: inside the flat one's, by less than a spacing.
  for (double physics::Vec3::*axis : {&physics::Vec3::x, &physics::Vec3::y, &physics::Vec3::z}) {
    EXPECT_GE(standing.lo.*axis, flat.lo.*axis - 1e-9);
    EXPECT_LE(standing.hi.*axis, flat.hi.*axis + 1e-9);
    EXPECT_GT((standing.hi.*axis - standing.lo.*axis) / (flat.hi.*axis - flat.lo.*axis), 0.9);
  }
  // The porosity is the box's, by volume (each extent + D): the turned specimen holds as many
  // particles a cubic metre as the flat one (whole blocks apart), its ragged faces made up for
  // inside.
  auto per_m3 = [&](const KeelSpecimen& k) {
    const physics::Vec3 e = k.hi - k.lo;
    return static_cast<double>(k.state.size()) / ((e.x + D) * (e.y + D) * (e.z + D));
  };
  EXPECT_NEAR(per_m3(standing) / per_m3(flat), 1.0, 0.03);
  EXPECT_NEAR(standing.porosity, 0.4, 0.02);
  box.bedding_deg = 45;
  const KeelSpecimen leaning = keel_specimen(D, r, 0.5, kLatticeFraction, box);
  EXPECT_NEAR(per_m3(leaning) / per_m3(flat), 1.0, 0.03);
  box.bedding_deg = 91;
  EXPECT_THROW(keel_specimen(D, r, 0.5, kLatticeFraction, box), std::invalid_argument);
}

// ridge.block_lattice = "random" in the shear box: the specimen's blocks each hold their own
// lattice turned at random, so its layers lie nowhere (fewer than a tenth of its particles on
// the flat specimen's layer planes, where all of the flat one's are), at the box's asked
// porosity (0.02), with no two blocks overlapping by more than 0.1% of a diameter; a bedding
// angle is refused. (Rubble of turned blocks holds fewer particles: in this small box, at
// most 0.55 of the flat specimen's lattice, so the porosity asked is 0.5.)
TEST(KeelShear, RandomBlockLatticesLeaveTheSpecimenWithoutLayers) {
  RidgeSpec r;
  r.porosity = 0.5;
  r.random_block_lattice = true;
  const double D = 0.25, layer = D * std::sqrt(2.0 / 3.0);
  ShearBoxSetup box = small_box();
  const KeelSpecimen k = keel_specimen(D, r, 0.5, kLatticeFraction, box);
  ASSERT_GT(k.blocks, 20);
  int off = 0;
  for (const auto& x : k.state.x) {
    const double u = (x.z - k.lo.z) / layer;
    off += std::abs(u - std::round(u)) > 0.05;
  }
  EXPECT_GT(off, static_cast<int>(0.9 * 0.9 * k.state.size())) << "particles on level layers";
  EXPECT_NEAR(k.porosity, 0.5, 0.02);
  double closest = 1e300;
  for (std::size_t i = 0; i < k.state.size(); ++i)
    for (std::size_t j = i + 1; j < k.state.size(); ++j)
      if (k.body[i] != k.body[j]) closest = std::min(closest, physics::norm(k.state.x[j] - k.state.x[i]));
  EXPECT_GE(closest, D * (1 - 1e-3 - 1e-9)) << "blocks overlap";
  box.bedding_deg = 45;
  EXPECT_THROW(keel_specimen(D, r, 0.5, kLatticeFraction, box), std::invalid_argument);
}

// ridge.freeze = "settled": rubble pressed together by its consolidation touches at more
// places than the generator left it, and each test freezes it there before it shears.
TEST(KeelShear, RubbleFrozenWhereItSettledHoldsMoreFreezeBondsThanAsBuilt) {
  RidgeSpec r = turned_frozen_rubble();
  const ShearBoxSetup box = quick_box();
  const int as_built = keel_specimen(0.25, r, 0.5, kLatticeFraction, box).freeze_bonds;
  r.freeze_settled = true;
  const KeelSpecimen settled = keel_specimen(0.25, r, 0.5, kLatticeFraction, box);
  EXPECT_EQ(settled.freeze_bonds, 0) << "nothing freezes before the consolidation";
  const KeelStrength k = keel_direct_shear(ridge_small_ice(), 0.25, settled, Backend::kCpu, box);
  ASSERT_EQ(k.points.size(), 2u);
  for (const ShearPoint& q : k.points) {
    EXPECT_GT(q.settled_freeze_bonds, as_built + as_built / 2) << "as built: " << as_built;
    EXPECT_GT(q.peak_shear, 0.0);
    // Some of them join the two halves' rubble through the plane the box shears along.
    EXPECT_GT(q.plane_freeze_bonds, 0);
    EXPECT_LT(q.plane_freeze_bonds, q.settled_freeze_bonds);
    EXPECT_GT(q.plane_bond_cohesion, 0.0);
  }
}

// The freeze bonds across the shear box's plane, the estimate of c that shears nothing: a
// bond counts when it joins two bodies, holds, and has its ends on the two sides of the
// plane; its strength share adds up.
TEST(KeelShear, FreezeBondsAcrossThePlaneAreThoseJoiningTwoBlocksThroughIt) {
  HostState s;
  for (const physics::Vec3 x : {physics::Vec3{0, 0, -0.1}, {0, 0, 0.1}, {0.3, 0, -0.1}, {0.3, 0, 0.1}, {0.6, 0, -0.1}})
    s.add_particle(x);
  const std::vector<long long> body{0, 1, 0, 1, 2};
  s.add_bond(0, 1, 0.2);   // blocks 0 and 1 through the plane: counts
  s.add_bond(2, 3, 0.2);   // the same, broken: does not
  s.add_bond(0, 2, 0.3);   // inside block 0: does not
  s.add_bond(1, 2, 0.36);  // blocks 1 and 0 through the plane: counts
  s.add_bond(2, 4, 0.3);   // blocks 0 and 2, both below: does not
  s.bonds[0].strength = 0.2f;
  s.bonds[3].strength = 0.3f;
  s.bond_state[1].status = physics::kBondBroken;
  const PlaneBonds p = freeze_bonds_across(s, body, 0.0);
  EXPECT_EQ(p.count, 2);
  EXPECT_NEAR(p.strength, 0.5, 1e-6);
  EXPECT_EQ(freeze_bonds_across(s, body, 0.2).count, 0) << "no bond reaches above z = 0.1";
  EXPECT_THROW(freeze_bonds_across(s, {0, 1}, 0.0), std::invalid_argument);
}

// The freeze share's solve: it finds the share of a target cohesion where c rises with the
// share (linearly with an offset, as the 12 x 6 x 6 box measured, or saturating), stops short
// when even a share of 1 is too weak, and never leaves (0, 1].
TEST(KeelFreezeShare, SecantFindsTheShareOfTheTargetCohesion) {
  auto within = [](const ShareSolve& s) {
    for (const ShareTrial& q : s.trials) EXPECT_TRUE(q.share > 0 && q.share <= 1) << q.share;
  };
  const ShareSolve linear = solve_freeze_share([](double s) { return 0.5e3 + 30e3 * s; }, 5e3, 0.01, 0.1e3, 0.0, 8);
  EXPECT_TRUE(linear.converged);
  EXPECT_NEAR(linear.trials.back().share, 0.15, 0.004);
  EXPECT_LE(linear.trials.size(), 5u);
  within(linear);
  const ShareSolve saturating =
      solve_freeze_share([](double s) { return 20e3 * s / (s + 0.2); }, 8e3, 0.5, 0.1e3, 0.0, 10);
  EXPECT_TRUE(saturating.converged);
  EXPECT_NEAR(saturating.trials.back().share, 0.4 / 3.0, 0.005);  // 20 s / (s + 0.2) = 8
  within(saturating);
  const ShareSolve weak = solve_freeze_share([](double s) { return 2e3 * s; }, 5e3, 0.1, 0.1e3, 0.0, 10);
  EXPECT_FALSE(weak.converged);
  EXPECT_DOUBLE_EQ(weak.trials.back().share, 1.0);
  within(weak);
  const ShareSolve none = solve_freeze_share([](double) { return -50.0; }, 5e3, 0.01, 0.1e3, 0.0, 10);
  EXPECT_FALSE(none.converged);
  within(none);
}
