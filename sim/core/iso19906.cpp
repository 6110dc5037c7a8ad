#include "sim/core/iso19906.h"

#include <cmath>

namespace icedem::iso {

namespace {
constexpr double kG = 9.81;
double rad(double deg) { return deg * M_PI / 180.0; }
double cot(double x) { return 1.0 / std::tan(x); }
}  // namespace

double aspect_ratio_term(double w, double h) { return std::exp(-w / (3.0 * h)) * std::sqrt(1.0 + 5.0 * h / w); }

double crushing(double w, double h, double c_r, Edition edition) {
  const double m = -0.16;
  const double n = h < 1.0 ? -0.5 + h / 5.0 : -0.3;
  const double f_ar = edition == Edition::k2019 ? aspect_ratio_term(w, h) : 0.0;
  return w * h * c_r * (std::pow(h / 1.0, n) * std::pow(w / h, m) + f_ar);
}

CroasdaleTerms croasdale(const SlopingInput& in) {
  const double a = rad(in.slope_deg), th = rad(in.rubble_angle_deg), phi = rad(in.rubble_friction_deg);
  const double mu = in.friction, w = in.width, h = in.thickness, hr = in.rubble_height;
  const double rw = in.water_density, ri = in.ice_density, e = in.porosity, muii = in.ice_ice_friction;
  const double xi = (std::sin(a) + mu * std::cos(a)) / (std::cos(a) - mu * std::sin(a));
  const double lc = std::pow(in.youngs_modulus * h * h * h / (12.0 * rw * kG * (1.0 - in.poisson * in.poisson)), 0.25);
  const double l = w + M_PI * M_PI * lc / 4.0;
  CroasdaleTerms t{};
  t.breaking = 0.68 * xi * in.flexural_strength * std::pow(rw * kG * std::pow(h, 5) / in.youngs_modulus, 0.25) * l;
  const double k = 1.0 - std::tan(th) / std::tan(a);
  t.push = hr > 0 ? w * hr * hr * muii * ri * kG * (1 - e) * k * k / (2.0 * std::tan(th)) : 0.0;
  const double p = 0.5 * muii * (muii + mu) * ri * kG * (1 - e) * hr * hr * std::sin(a) * (cot(th) - cot(a)) * k +
                   0.5 * (muii + mu) * ri * kG * (1 - e) * hr * hr * std::cos(a) * cot(a) * k +
                   hr * h * ri * kG * (std::sin(a) + mu * std::cos(a)) / std::sin(a);
  t.rideup = w * p / (std::cos(a) - mu * std::sin(a));
  t.lift = xi * w * hr * k * (0.5 * hr * ri * kG * (1 - e) * (cot(th) - cot(a) + std::tan(phi) * k) + in.cohesion);
  t.turning = 1.5 * w * h * h * ri * kG * std::cos(a) / (std::sin(a) - mu * std::cos(a));
  t.total = (t.breaking + t.push + t.rideup + t.lift + t.turning) / (1.0 - t.breaking / (in.flexural_strength * l * h));
  return t;
}

double ralston(const SlopingInput& in, double dt) {
  const double a = rad(in.slope_deg), mu = in.friction, d = in.width, h = in.thickness, sf = in.flexural_strength;
  const double gr =
      (std::sin(a) + a / std::cos(a)) / (2.0 * mu * a * std::cos(a) + 0.5 * M_PI * std::sin(a) * std::sin(a));
  const double g = in.ice_density * kG * d * d / (4.0 * sf * h);
  const double y = 2.711;  // Tresca
  const double x = 1.0 + 1.0 / std::sqrt(3.0 * g + y / 2.0);
  const double hb = (sf * h * h / 3.0) * std::tan(a) / (1.0 - gr * mu) *
                    (g * (x - 1.0) * (x + 2.0) + (1.0 + y * x * std::log(x)) / (x - 1.0));
  const double wgt = in.ice_density * kG * in.rubble_height * (d * d - dt * dt) / (4.0 * std::cos(a));
  const double K = std::comp_ellint_1(std::sin(a)), E = std::comp_ellint_2(std::sin(a));
  const double f = mu * K * std::cos(a) + std::sin(a);
  const double hr = wgt * (std::tan(a) + mu * (E - f * gr * std::cos(a))) / (1.0 - gr * mu);
  return hb + hr;
}

double ridge_keel(double w, double hk, double c, double phi_deg, double eta, double rho_w, double rho_i) {
  const double mu = std::tan(rad(45.0 + 0.5 * phi_deg));
  const double gamma_e = (1.0 - eta) * (rho_w - rho_i) * kG;
  return mu * hk * w * (0.5 * hk * mu * gamma_e + 2.0 * c) * (1.0 + hk / (6.0 * w));
}

}  // namespace icedem::iso
