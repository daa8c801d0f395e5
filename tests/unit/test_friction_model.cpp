// robots/friction.hpp: friction_tanh (the one tanh of the smooth friction
// laws) against std::tanh, and the joint friction law it shapes.
#include "backdrive/robots/friction.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace backdrive::robots {
namespace {

TEST(FrictionTanh, AgreesWithStdTanhEverywhere) {
  double worst = 0.0;
  // dense over the part that is computed, and across the ±1 cut at 19.1
  for (double x = -25.0; x <= 25.0; x += 1.3e-4) {
    worst = std::max(worst, std::fabs(friction_tanh(x) - std::tanh(x)));
  }
  for (double x = 1e-300; x < 1.0; x *= 1.7) {  // tiny arguments: absolute error only
    worst = std::max(worst, std::fabs(friction_tanh(x) - std::tanh(x)));
    worst = std::max(worst, std::fabs(friction_tanh(-x) - std::tanh(-x)));
  }
  EXPECT_LT(worst, 3e-16);
}

TEST(FrictionTanh, OddBoundedAndExactAtTheEnds) {
  for (double x = 0.0; x <= 40.0; x += 0.01) {
    EXPECT_EQ(friction_tanh(-x), -friction_tanh(x)) << x;
    EXPECT_LE(std::fabs(friction_tanh(x)), 1.0) << x;
    EXPECT_GE(friction_tanh(x), 0.0) << x;  // the sign of q̇: friction never pushes
  }
  EXPECT_EQ(friction_tanh(19.2), 1.0);
  EXPECT_EQ(friction_tanh(-1e6), -1.0);
  EXPECT_EQ(friction_tanh(std::numeric_limits<double>::infinity()), 1.0);
  EXPECT_EQ(friction_tanh(-std::numeric_limits<double>::infinity()), -1.0);
  EXPECT_EQ(friction_tanh(0.0), 0.0);
  EXPECT_TRUE(std::isnan(friction_tanh(std::numeric_limits<double>::quiet_NaN())));
}

TEST(JointFriction, CoulombViscousAndDissipative) {
  JointFriction f;
  f.coulomb = 0.25;
  f.viscous = 0.1;
  f.smoothing_velocity = 0.01;
  EXPECT_NEAR(f.force(0.0, 1.0), 0.25 + 0.1, 1e-15);            // saturated Coulomb plus viscous
  EXPECT_NEAR(f.force(0.0, -0.003), 0.25 * std::tanh(-0.3) - 0.0003, 1e-15);
  for (double v = -0.5; v <= 0.5; v += 1e-3) EXPECT_GE(v * f.force(0.0, v), 0.0) << v;
  f.profile_size = 2;  // a position-dependent Coulomb level, held beyond the ends
  f.profile_position = {0.0, 1.0};
  f.profile_coulomb = {0.1, 0.3};
  EXPECT_NEAR(f.coulomb_at(0.5), 0.2, 1e-15);
  EXPECT_NEAR(f.coulomb_at(-2.0), 0.1, 1e-15);
  EXPECT_NEAR(f.coulomb_at(3.0), 0.3, 1e-15);
}

}  // namespace
}  // namespace backdrive::robots
