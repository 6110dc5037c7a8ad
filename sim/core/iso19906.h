#pragma once
// ISO 19906 reference ice actions (the 2010 forms as implemented in OpenFAST's IceFloe, and
// the 2019 crushing form), for comparing with the DEM loads. SI units; forces in N.
// g = 9.81 m/s^2 as IceFloe.

namespace icedem::iso {

enum class Edition { k2010, k2019 };

// The aspect-ratio term of ISO 19906:2019 (A.8.2.4.3.3): f_AR = exp(-w / 3h) sqrt(1 + 5 h / w).
double aspect_ratio_term(double width, double thickness);

// Crushing on a vertical structure (A.8.2.4.3.3): F = w h C_R [(h/h1)^n (w/h)^m + f_AR],
// h1 = 1 m, m = -0.16, n = -0.5 + h/5 for h < 1 m, -0.3 for h >= 1 m; the 2010 edition has
// no f_AR term.
double crushing(double width, double thickness, double c_r, Edition edition = Edition::k2019);

struct SlopingInput {
  double width;                // waterline diameter w, m
  double thickness;            // h, m
  double slope_deg;            // a, from the horizontal
  double friction;             // ice-structure mu
  double flexural_strength;    // sigma_f, Pa
  double youngs_modulus;       // E, Pa
  double poisson;              // nu
  double water_density;        // rho_w
  double ice_density;          // rho_i
  double rubble_height;        // h_r, m (0: no ride-up rubble)
  double porosity;             // e of the rubble
  double rubble_angle_deg;     // theta
  double rubble_friction_deg;  // phi
  double ice_ice_friction;     // mu_ii
  double cohesion;             // c, Pa
};

struct CroasdaleTerms {
  double breaking, push, rideup, lift, turning, total;  // H_B, H_P, H_R, H_L, H_T, F_H
};

// Croasdale 2-D with the 3-D term (A.8.2.4.4; Croasdale and Cammaert 1994).
CroasdaleTerms croasdale(const SlopingInput& in);

// Ralston (IEC 61400-3 Annex E form) for a cone with top (neck) diameter `top_diameter`;
// ice density in G (as IceFloe). Returns the horizontal force H_B + H_R.
double ralston(const SlopingInput& in, double top_diameter);

// First-year ridge keel, passive failure (ISO 19906 A.8.2.4.5, after Dolgopolov et al. 1975):
// F_K = mu_phi h_k w (h_k mu_phi gamma_e / 2 + 2 c) (1 + h_k / (6 w)), mu_phi = tan(45 deg +
// phi/2), gamma_e = (1 - eta) (rho_w - rho_i) g; keel depth h_k below the consolidated layer's
// bottom, structure width w, keel cohesion c (Pa), friction angle phi, macro-porosity eta.
double ridge_keel(double width, double keel_depth, double cohesion, double friction_deg, double porosity,
                  double water_density, double ice_density);

}  // namespace icedem::iso
