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

TEST(ContactLaw, DampingRatioFromRestitution) {
  EXPECT_NEAR(damping_ratio_from_restitution(1.0), 0.0, 1e-15);
  // e = exp(-pi zeta / sqrt(1 - zeta^2)) inverted.
  const double z = damping_ratio_from_restitution(0.5);
  EXPECT_NEAR(std::exp(-M_PI * z / std::sqrt(1 - z * z)), 0.5, 1e-12);
}
