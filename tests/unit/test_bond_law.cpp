// Claims about the bond law as pure functions (eq. 1 of the paper).
#include <gtest/gtest.h>

#include "sim/physics/bond_law.h"
#include "sim/physics/contact_law.h"

using namespace icedem::physics;

TEST(BondLaw, SofteningFactorIsSecantOfEnvelope) {
  // On the envelope: F/Fmax = r for r <= 1, (1.5 - r)/0.5 on the softening branch, 0 after.
  EXPECT_DOUBLE_EQ(softening_envelope(0.5, 1.5), 0.5);
  EXPECT_DOUBLE_EQ(softening_envelope(1.0, 1.5), 1.0);
  EXPECT_DOUBLE_EQ(softening_envelope(1.25, 1.5), 0.5);
  EXPECT_DOUBLE_EQ(softening_envelope(1.5, 1.5), 0.0);
  for (double r : {1.0, 1.1, 1.25, 1.4}) EXPECT_NEAR(softening_factor(r, 1.5) * r, softening_envelope(r, 1.5), 1e-14);
  EXPECT_EQ(softening_factor(1.6, 1.5), 0.0);
}

// The contact's force is clipped at zero, so it ends before the spring-dashpot's half period
// and the sphere leaves faster than the linear law's e = exp(-pi zeta / sqrt(1 - zeta^2)):
// the damping ratio is found for the clipped law (Schwager & Poeschel 2007), whose
// restitution at a ratio is checked against the closed form of the unclipped law's exit
// velocity at the time the clipped force reaches zero, integrated here step by step.
TEST(ContactLaw, DampingRatioFromRestitution) {
  EXPECT_NEAR(damping_ratio_from_restitution(1.0), 0.0, 1e-15);
  for (double e : {0.1, 0.3, 0.5, 0.9}) {
    const double z = damping_ratio_from_restitution(e);
    EXPECT_NEAR(clipped_restitution(z), e, 1e-12);
    // A unit oscillator x'' = -x - 2 z x' from x = 0, x' = 1 until the force x + 2 z x' is zero.
    double x = 0, v = 1;
    const double h = 1e-5;
    for (int k = 0; k < 10000000; ++k) {
      const double a = -(x + 2 * z * v);
      if (k > 0 && a >= 0) break;
      const double v_half = v + 0.5 * h * a;
      x += h * v_half;
      v = v_half + 0.5 * h * (-(x + 2 * z * v_half));
    }
    EXPECT_NEAR(-v, e, 2e-3 * e + 1e-4) << "restitution " << e;
    if (z < 1) {
      EXPECT_GT(e, std::exp(-M_PI * z / std::sqrt(1 - z * z)));
    }
  }
}
