// The model functions run inside the 1 kHz tick: they must not allocate and
// must be noexcept. A counting global operator new watches every call.

#include "backdrive/robots/load.hpp"
#include "backdrive/robots/robots.hpp"
#include "robot_checks.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#define BACKDRIVE_COUNT_EVERY_ALLOCATION
#include "alloc_counter.hpp"

namespace backdrive::robots {
namespace {

template <RobotModel M>
void expect_noexcept() {
  using Q = Vector<M::kDof>;
  using X = Vector<M::kTaskDim>;
  const M* m = nullptr;
  const Q* q = nullptr;
  const X* x = nullptr;
  static_assert(noexcept(forward_kinematics(*m, *q)));
  static_assert(noexcept(inverse_kinematics(*m, *x)));
  static_assert(noexcept(jacobian(*m, *q)));
  static_assert(noexcept(jacobian_dot(*m, *q, *q)));
  static_assert(noexcept(mass_matrix(*m, *q)));
  static_assert(noexcept(coriolis_matrix(*m, *q, *q)));
  static_assert(noexcept(coriolis(*m, *q, *q)));
  static_assert(noexcept(gravity(*m, *q)));
  static_assert(noexcept(friction(*m, *q, *q)));
  static_assert(noexcept(potential_energy(*m, *q)));
  static_assert(noexcept(singularity(*m, *q)));
}

/// Call every model function n times on varying states; return the allocations seen.
template <RobotModel M>
long allocations_during_ticks(const M& m, int n) {
  using Q = Vector<M::kDof>;
  using X = Vector<M::kTaskDim>;
  const X centre = 0.5 * (m.workspace_min + m.workspace_max);
  double sink = 0.0;
  const long before = backdrive::test::alloc::count.load();
  for (int k = 0; k < n; ++k) {
    const X x = centre + 0.01 * X::Constant(std::sin(0.01 * k));
    const auto ik = inverse_kinematics(m, x);
    const Q q = ik.q;
    const Q qd = Q::Constant(0.1 * std::cos(0.02 * k));
    sink += forward_kinematics(m, q).sum() + jacobian(m, q).sum() + jacobian_dot(m, q, qd).sum() +
            mass_matrix(m, q).sum() + coriolis_matrix(m, q, qd).sum() + coriolis(m, q, qd).sum() +
            gravity(m, q).sum() + friction(m, q, qd).sum() + potential_energy(m, q) +
            singularity(m, q).measure;
  }
  const long after = backdrive::test::alloc::count.load();
  EXPECT_TRUE(std::isfinite(sink));
  return after - before;
}

TEST(RobotModelsRealTime, AreNoexcept) {
  expect_noexcept<FiveBar>();
  expect_noexcept<ScrewModule>();
  expect_noexcept<CartesianBelt>();
  expect_noexcept<ManusVertical>();
  SUCCEED();
}

TEST(RobotModelsRealTime, AllocateNothing) {
  const auto fb = load_five_bar(test::robots_dir() / "manus.yaml");
  const auto gen = load_five_bar(test::test_robots_dir() / "five_bar_general.yaml");
  const auto sm = load_screw_module(test::robots_dir() / "vertical.yaml");
  const auto cb = load_cartesian_belt(test::robots_dir() / "motus.yaml");
  const auto mv = load_manus_vertical(test::robots_dir() / "manus_vertical.yaml");
  // The counter does see allocations (so a zero below means something).
  const long before = backdrive::test::alloc::count.load();
  void* probe = ::operator new(16);  // a direct call: never elided
  ::operator delete(probe);
  ASSERT_EQ(backdrive::test::alloc::count.load() - before, 1);

  EXPECT_EQ(allocations_during_ticks(fb, 1000), 0);
  EXPECT_EQ(allocations_during_ticks(gen, 1000), 0);
  EXPECT_EQ(allocations_during_ticks(sm, 1000), 0);
  EXPECT_EQ(allocations_during_ticks(cb, 1000), 0);
  EXPECT_EQ(allocations_during_ticks(mv, 1000), 0);
}

}  // namespace
}  // namespace backdrive::robots
