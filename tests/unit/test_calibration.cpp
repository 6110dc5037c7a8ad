// Claims: the virtual tests measure what their formulas say (a stronger bond gives a
// proportionally stronger specimen), and calibration round-trips: the factors it returns
// reproduce the target strengths within 5% when the tests are run again.
#include <gtest/gtest.h>

#include "sim/calibration/calibration.h"

using namespace icedem;

namespace {
IceMaterial ice() {
  IceMaterial m;
  m.density = 930;
  m.flexural_strength = 0.85e6;
  m.compressive_strength = 2.0e6;
  return m;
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
  const SpecimenResult c = uniaxial_compression(ice(), 0.25, 0.5, Backend::kCpu);
  EXPECT_GT(c.strength, 0.5e6);
  EXPECT_NEAR(c.modulus / 1.0e9, 1.0, 0.5) << "about the bond modulus";
}

TEST(Calibration, RoundTripHitsTargets) {
  IceMaterial target = ice();
  target.flexural_strength = 0.6e6;
  target.compressive_strength = 2.5e6;
  // Four layers (h/D = 4): there the macro strengths follow the bond strengths smoothly. At
  // two layers the bending strength jumps by +-30% with small changes of the bond strength
  // (the fracture path changes), see docs/calibration.md.
  const double h = 1.0;
  const CalibrationResult r = calibrate(target, 0.25, h, Backend::kCpu);
  ASSERT_TRUE(r.converged) << r.steps.size() << " iterations";
  const SpecimenResult f = three_point_bending(r.material, 0.25, h, Backend::kCpu);
  const SpecimenResult c = uniaxial_compression(r.material, 0.25, h, Backend::kCpu);
  EXPECT_NEAR(f.strength / target.flexural_strength, 1.0, 0.05);
  EXPECT_NEAR(c.strength / target.compressive_strength, 1.0, 0.05);
}
