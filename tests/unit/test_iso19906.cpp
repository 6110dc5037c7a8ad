// Claims: the ISO 19906 reference formulas reproduce the regression values of OpenFAST's
// IceFloe test log and of the 2019 crushing form (../shared/reference/anchors.md) to 1e-4
// relative; Ralston's ride-up term is the rubble's.
#include <gtest/gtest.h>

#include "sim/core/iso19906.h"

using namespace icedem::iso;

TEST(Iso19906, CrushingRegression) {
  // 2010 form (IceFloe's log) and the 2019 form with the aspect-ratio term (anchors.md).
  EXPECT_NEAR(crushing(5.0, 1.0, 2.2e6, Edition::k2010) / 8.50271e6, 1.0, 1e-4);
  EXPECT_NEAR(crushing(5.0, 1.0, 2.2e6) / 11.4409e6, 1.0, 1e-4);
  EXPECT_NEAR(crushing(4.0, 0.5, 2.4e6) / 4.96623e6, 1.0, 1e-4);
  EXPECT_NEAR(crushing(0.9, 0.5, 2.4e6) / 2.44919e6, 1.0, 1e-4);
  // In the rigs' 0.5 m ice the 2019 form is 9.4% above the 2010 one for the 4 m cylinders and
  // 89% for the truss's 0.9 m chords (the f_AR term grows as w/h falls).
  EXPECT_NEAR(crushing(4.0, 0.5, 2.4e6) / crushing(4.0, 0.5, 2.4e6, Edition::k2010), 1.0936, 0.0005);
  EXPECT_NEAR(crushing(0.9, 0.5, 2.4e6) / crushing(0.9, 0.5, 2.4e6, Edition::k2010), 1.888, 0.001);
}

namespace {
SlopingInput icefloe_cone() {
  SlopingInput in{};
  in.width = 5.0;
  in.thickness = 1.0;
  in.slope_deg = 60.0;
  in.friction = 0.15;
  in.flexural_strength = 0.7e6;
  in.youngs_modulus = 8.0e9;
  in.poisson = 0.3;
  in.water_density = 999.8;
  in.ice_density = 916.2;
  in.rubble_height = 3.0;
  in.porosity = 0.3;
  in.rubble_angle_deg = 40.0;
  in.rubble_friction_deg = 45.0;
  in.ice_ice_friction = 0.05;
  in.cohesion = 0.0;
  return in;
}
}  // namespace

TEST(Iso19906, CroasdaleRegression) {
  const CroasdaleTerms t = croasdale(icefloe_cone());
  EXPECT_NEAR(t.breaking / 1.84414e6, 1.0, 1e-4);
  EXPECT_NEAR(t.rideup / 0.408262e6, 1.0, 1e-4);
  EXPECT_NEAR(t.lift / 0.209678e6, 1.0, 1e-4);
  EXPECT_NEAR(t.turning / 0.042609e6, 1.0, 1e-4);
  EXPECT_NEAR(t.push / 0.002242e6, 1.0, 2e-4);  // given to 4 digits
  EXPECT_NEAR(t.total / 2.65997e6, 1.0, 1e-4);
}

TEST(Iso19906, RalstonRegression) {
  SlopingInput in = icefloe_cone();
  in.rubble_height = 2.5;
  EXPECT_NEAR(ralston(in, 1.5) / 3.74475e6, 1.0, 1e-4);
}

TEST(Iso19906, Jz20BreakingTermBracketsFieldLoad) {
  // anchors.md: D 2.85 m, 65 deg, h 0.23 m, sigma_f 0.5-0.7 MPa, mu 0.10-0.15, E 1-3 GPa gives
  // H_B between 89 and 157 kN, around the 117 kN measured.
  SlopingInput in = icefloe_cone();
  in.width = 2.85;
  in.thickness = 0.23;
  in.slope_deg = 65.0;
  double lo = 1e30, hi = 0;
  for (double sf : {0.5e6, 0.7e6})
    for (double mu : {0.10, 0.15})
      for (double e : {1e9, 3e9}) {
        in.flexural_strength = sf;
        in.friction = mu;
        in.youngs_modulus = e;
        const double hb = croasdale(in).breaking;
        lo = std::min(lo, hb);
        hi = std::max(hi, hb);
      }
  EXPECT_NEAR(lo / 89e3, 1.0, 0.03);
  EXPECT_NEAR(hi / 157e3, 1.0, 0.03);
}

TEST(Iso19906, RidgeKeelPassiveFailure) {
  // Hand-computed from A.8.2.4.5: w = 10 m, h_k = 5 m, c = 10 kPa, phi = 35 deg, eta = 0.3,
  // rho_w = 1025, rho_i = 910: mu_phi = tan 62.5 deg = 1.920982, gamma_e = 789.705 N/m^3,
  // F_K = 1.920982 x 5 x 10 x (5 x 1.920982 x 789.705 / 2 + 20000) x (1 + 5/60) = 2.475688 MN.
  EXPECT_NEAR(ridge_keel(10.0, 5.0, 10e3, 35.0, 0.3, 1025.0, 910.0) / 2.475688e6, 1.0, 1e-6);
  // A cohesionless keel on a 4 m leg, 3 m deep: 59.011 kN (the buoyancy term alone).
  EXPECT_NEAR(ridge_keel(4.0, 3.0, 0.0, 35.0, 0.3, 1025.0, 910.0) / 59011.49, 1.0, 1e-6);
  // It grows with depth faster than linearly and with cohesion linearly.
  EXPECT_GT(ridge_keel(10, 6, 0, 35, 0.3, 1025, 910) / ridge_keel(10, 3, 0, 35, 0.3, 1025, 910), 4.0);
  const double c0 = ridge_keel(10, 5, 0, 35, 0.3, 1025, 910), c1 = ridge_keel(10, 5, 1e4, 35, 0.3, 1025, 910),
               c2 = ridge_keel(10, 5, 2e4, 35, 0.3, 1025, 910);
  EXPECT_NEAR(c2 - c1, c1 - c0, 1e-6 * c2);
}
