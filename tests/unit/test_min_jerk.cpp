#include "backdrive/trajectory/min_jerk.hpp"

#include <gtest/gtest.h>

#include <cmath>

using backdrive::HoffArbibGenerator;
using backdrive::MinJerkSample;
using backdrive::MinJerkTrajectory;
using backdrive::Vector2;

namespace {

// General quintic from (x, v, a) at t0 to (xf, 0, 0) at tf: the reference a
// perturbed Hoff-Arbib generator must follow (minimum jerk with free start state).
struct Quintic {
  double c[6];
  Quintic(double x0, double v0, double a0, double xf, double T) {
    c[0] = x0;
    c[1] = v0;
    c[2] = a0 / 2.0;
    const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
    c[3] = (20 * (xf - x0) - (12 * v0) * T - (3 * a0) * T2) / (2 * T3);
    c[4] = (-30 * (xf - x0) + (16 * v0) * T + (3 * a0) * T2) / (2 * T4);
    c[5] = (12 * (xf - x0) - (6 * v0) * T - a0 * T2) / (2 * T5);
  }
  double operator()(double t) const {
    return c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
  }
};

}  // namespace

TEST(MinJerkProfile, CorrectedPolynomialOf000Eq8) {
  // 10τ³ − 15τ⁴ + 6τ⁵, not 16τ⁵ as 000 eq. (8) prints: the move must end at the target.
  EXPECT_DOUBLE_EQ(backdrive::min_jerk_profile(0.0).s, 0.0);
  EXPECT_DOUBLE_EQ(backdrive::min_jerk_profile(1.0).s, 1.0);
  EXPECT_DOUBLE_EQ(backdrive::min_jerk_profile(0.5).s, 0.5);
  const auto end = backdrive::min_jerk_profile(1.0);
  EXPECT_NEAR(end.ds, 0.0, 1e-12);
  EXPECT_NEAR(end.dds, 0.0, 1e-12);
  // Peak velocity 1.875 at mid-move.
  EXPECT_DOUBLE_EQ(backdrive::min_jerk_profile(0.5).ds, 1.875);
  // With the misprinted 16τ⁵ the profile at τ = 1 would be 11.
  EXPECT_NE(10.0 - 15.0 + 16.0, backdrive::min_jerk_profile(1.0).s);
}

TEST(MinJerkTrajectory, DerivativesMatchFiniteDifferences) {
  const Vector2 a(0.0, 0.0), b(0.1, -0.14);
  const MinJerkTrajectory<2> traj(a, b, 1.0, 2.0);
  const double h = 1e-6;
  for (double t = 1.05; t < 2.95; t += 0.1) {
    const auto s = traj.sample(t);
    const Vector2 v_fd = (traj.sample(t + h).position - traj.sample(t - h).position) / (2 * h);
    const Vector2 a_fd = (traj.sample(t + h).velocity - traj.sample(t - h).velocity) / (2 * h);
    EXPECT_LT((s.velocity - v_fd).norm(), 1e-7);
    EXPECT_LT((s.acceleration - a_fd).norm(), 1e-5);
  }
  EXPECT_EQ(traj.sample(0.0).position, a);
  EXPECT_EQ(traj.sample(5.0).position, b);
}

TEST(HoffArbib, UnperturbedReproducesClosedFormTo1e6OfMoveLength) {
  const Vector2 x0(0.6, 0.0), xf(0.6 + 0.1, 0.1);
  const double T = 1.5, dt = 0.001;
  const double length = (xf - x0).norm();
  MinJerkTrajectory<2> closed(x0, xf, 0.0, T);
  HoffArbibGenerator<2> gen(dt, 3);
  gen.start(x0, xf, 0.0, T);
  double worst = 0.0;
  for (int k = 1; k <= static_cast<int>(T / dt) + 100; ++k) {
    const auto& s = gen.step();
    worst = std::max(worst, (s.position - closed.sample(k * dt).position).norm());
  }
  EXPECT_LT(worst / length, 1e-6) << "worst deviation " << worst << " m";
  EXPECT_TRUE(gen.finished());
  EXPECT_EQ(gen.state().position, xf);
}

TEST(HoffArbib, PerturbedMidMoveReplansToSameEndTime) {
  const double T = 2.0, dt = 0.001;
  backdrive::Vector1 x0, xf;
  x0 << 0.0;
  xf << 0.14;
  HoffArbibGenerator<1> gen(dt, 3);
  gen.start(x0, xf, 0.0, T);
  for (int k = 0; k < 800; ++k) gen.step();
  // Push the state: 2 cm back, with a velocity and acceleration of its own.
  MinJerkSample<1> pushed = gen.state();
  pushed.position[0] -= 0.02;
  pushed.velocity[0] = -0.05;
  pushed.acceleration[0] = 0.3;
  gen.set_state(pushed);
  const double t_push = gen.time();
  const Quintic replanned(pushed.position[0], pushed.velocity[0], pushed.acceleration[0], xf[0],
                          T - t_push);
  double worst = 0.0;
  for (int k = 1; gen.time() < T - 1e-9; ++k) {
    const auto& s = gen.step();
    worst = std::max(worst, std::abs(s.position[0] - replanned(k * dt)));
  }
  EXPECT_LT(worst / 0.14, 1e-5) << "worst deviation from the re-planned quintic " << worst;
  // The last few ticks run on the floored horizon, so t_f lands within 1e-8 m ...
  EXPECT_NEAR(gen.state().position[0], 0.14, 1e-8);
  EXPECT_NEAR(gen.time(), T, 1e-9);
  // ... and from t_f on the target is held exactly.
  gen.step();
  EXPECT_DOUBLE_EQ(gen.state().position[0], 0.14);
  EXPECT_DOUBLE_EQ(gen.state().velocity[0], 0.0);
}

TEST(HoffArbib, DoesNotBlowUpNearTheEndTime) {
  // A large error discovered a few ticks before t_f: the floored horizon keeps the
  // gains bounded (no jerk of 60/D³ with D -> 0), then the target is held.
  const double dt = 0.001;
  backdrive::Vector1 x0, xf;
  x0 << 0.0;
  xf << 0.1;
  HoffArbibGenerator<1> gen(dt, 3);
  gen.start(x0, xf, 0.0, 1.0);
  for (int k = 0; k < 998; ++k) gen.step();
  MinJerkSample<1> s = gen.state();
  s.position[0] = 0.05;  // 5 cm behind with 2 ms left
  gen.set_state(s);
  double max_velocity = 0.0;
  for (int k = 0; k < 10; ++k) {
    const auto& st = gen.step();
    ASSERT_TRUE(std::isfinite(st.position[0]));
    max_velocity = std::max(max_velocity, std::abs(st.velocity[0]));
  }
  // Bound: with D floored at 3 ms, one tick moves at most 60/D³·e·dt³/6 + … ≈ a
  // fraction of the error; the velocity stays below e / D_min · 2.
  EXPECT_LT(max_velocity, 0.05 / 0.003 * 2.0);
  EXPECT_DOUBLE_EQ(gen.state().position[0], 0.1);
  EXPECT_DOUBLE_EQ(gen.state().velocity[0], 0.0);
}
