#include "app/calibrate.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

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
}  // namespace

int calibrate_scene(const std::string& path, const std::vector<std::string>& sets, const std::string& backend,
                    const std::string& json, bool force) {
  if (!json.empty())
    if (const std::string why = why_not_replace(json, force); !why.empty()) {
      std::fprintf(stderr, "icedem calibrate: %s\n", why.c_str());
      return 2;
    }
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

}  // namespace icedem::app
