// Sensor models: encoder quantization, F/T bias, noise, bandwidth, saturation, frame.

#include "backdrive/hal/sim/random.hpp"
#include "backdrive/hal/sim/sensors.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace {

using backdrive::Vector1;
using backdrive::Vector2;
using backdrive::Vector3;
using namespace backdrive::hal::sim;

TEST(SimEncoder, QuantizesInStepsOfOneCount) {
  const double dq = quantum_from_counts_per_rev(4096.0);
  EXPECT_DOUBLE_EQ(dq, 2.0 * 3.141592653589793 / 4096.0);
  EXPECT_DOUBLE_EQ(quantum_from_counts_per_metre(1e5), 1e-5);
  const Vector2 quantum(dq, 1e-5);
  std::set<long long> counts;
  for (int k = 0; k < 2000; ++k) {
    const Vector2 q(1e-6 * k * 7.0, 1e-8 * k * 3.0);  // slow ramps
    const Vector2 m = quantize<2>(q, quantum);
    EXPECT_LE(std::abs(m(0) - q(0)), dq / 2 + 1e-15);
    EXPECT_LE(std::abs(m(1) - q(1)), 0.5e-5 + 1e-15);
    const double c = m(0) / dq;
    EXPECT_NEAR(c, std::round(c), 1e-9);  // always a whole number of counts
    counts.insert(std::llround(c));
  }
  // The 14 mrad ramp crosses 14e-3 / dq ≈ 9 count boundaries: consecutive counts, nothing between.
  EXPECT_EQ(counts.size(), 10u);
  EXPECT_EQ(*counts.rbegin() - *counts.begin(), 9);
}

TEST(SimEncoder, ZeroQuantumIsIdeal) {
  const Vector2 q(0.123456789, -2.5);
  EXPECT_EQ(quantize<2>(q, Vector2::Zero()), q);
}

TEST(SimForceSensor, BiasAndFrameRotation) {
  ForceSensorParams<2> p;
  p.bias_N << 0.5, -0.25;
  p.rotation_world_sensor = yaw_rotation<2>(3.141592653589793 / 2.0);  // sensor x = world y
  ForceSensor<2> s(p);
  SimRng rng(1);
  const Vector2 zero = s.sample(Vector2::Zero(), 0.001, rng);
  EXPECT_EQ(zero, p.bias_N);
  const Vector2 f = s.sample(Vector2(3.0, 0.0), 0.001, rng);  // world +x is sensor −y
  EXPECT_NEAR(f(0), 0.5, 1e-12);
  EXPECT_NEAR(f(1), -3.0 - 0.25, 1e-12);
  // Rotating back with the reported rotation recovers the world force.
  const Vector2 world = p.rotation_world_sensor * (f - p.bias_N);
  EXPECT_NEAR((world - Vector2(3.0, 0.0)).norm(), 0.0, 1e-12);
}

TEST(SimForceSensor, YawRotation3DTurnsAboutZ) {
  const auto r = yaw_rotation<3>(0.3);
  EXPECT_NEAR((r * Vector3::UnitZ() - Vector3::UnitZ()).norm(), 0.0, 1e-15);
  EXPECT_NEAR((r.transpose() * r - backdrive::Matrix3::Identity()).norm(), 0.0, 1e-15);
  EXPECT_EQ(yaw_rotation<1>(1.0)(0, 0), 1.0);
}

TEST(SimForceSensor, SaturatesPerAxis) {
  ForceSensorParams<2> p;
  p.saturation_N = 50.0;
  ForceSensor<2> s(p);
  SimRng rng(1);
  const Vector2 f = s.sample(Vector2(80.0, -10.0), 0.001, rng);
  EXPECT_EQ(f, Vector2(50.0, -10.0));
  EXPECT_TRUE(s.saturated());
  EXPECT_EQ(s.sample(Vector2(-900.0, 49.0), 0.001, rng), Vector2(-50.0, 49.0));
  s.sample(Vector2(1.0, 1.0), 0.001, rng);
  EXPECT_FALSE(s.saturated());
}

TEST(SimForceSensor, FirstOrderBandwidth) {
  ForceSensorParams<1> p;
  p.bandwidth_hz = 10.0;  // τ = 1/(2π·10) ≈ 15.9 ms
  ForceSensor<1> s(p);
  SimRng rng(1);
  const double tau = 1.0 / (2.0 * 3.141592653589793 * 10.0);
  const double dt = tau / 100.0;
  double y = 0.0;
  for (int k = 0; k < 100; ++k) y = s.sample(Vector1::Constant(10.0), dt, rng)(0);
  EXPECT_NEAR(y, 10.0 * (1.0 - std::exp(-1.0)), 1e-9);  // 63 % after one time constant
  for (int k = 0; k < 1000; ++k) y = s.sample(Vector1::Constant(10.0), dt, rng)(0);
  EXPECT_NEAR(y, 10.0, 1e-3);
  // A 100 Hz sine is attenuated to about 1/sqrt(1 + 10²).
  s.reset();
  double peak = 0.0;
  const double h = 1e-5;
  for (int k = 0; k < 200000; ++k) {
    const double v = s.sample(Vector1::Constant(std::sin(2.0 * 3.141592653589793 * 100.0 * k * h)), h, rng)(0);
    if (k > 100000) peak = std::max(peak, std::abs(v));
  }
  EXPECT_NEAR(peak, 1.0 / std::sqrt(101.0), 2e-3);
}

TEST(SimForceSensor, NoiseHasItsStandardDeviation) {
  ForceSensorParams<2> p;
  p.noise_std_N = 0.2;
  ForceSensor<2> s(p);
  SimRng rng(9);
  double sum = 0.0, sum2 = 0.0;
  const int n = 50000;
  for (int k = 0; k < n; ++k) {
    const double v = s.sample(Vector2::Zero(), 0.001, rng)(1);
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.005);
  EXPECT_NEAR(sd, 0.2, 0.005);
}

TEST(SimRng, DeterministicAndStreamsDiffer) {
  SimRng a(5), b(5), c(derive_seed(5, 1));
  for (int k = 0; k < 100; ++k) {
    const double x = a.gaussian();
    ASSERT_EQ(x, b.gaussian());
    ASSERT_NE(x, c.gaussian());
  }
  SimRng u(3);
  for (int k = 0; k < 1000; ++k) {
    const double x = u.uniform();
    ASSERT_GE(x, 0.0);
    ASSERT_LT(x, 1.0);
  }
}

}  // namespace
