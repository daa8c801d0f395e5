#pragma once
// Core vocabulary of backdrive: fixed-size Eigen aliases, durations, states.
// SI units everywhere: m, rad, N, N·m, kg, s.

#include <Eigen/Core>
#include <chrono>
#include <cstdint>

namespace backdrive {

template <int N>
using Vector = Eigen::Matrix<double, N, 1>;
template <int Rows, int Cols = Rows>
using Matrix = Eigen::Matrix<double, Rows, Cols>;

using Vector1 = Vector<1>;
using Vector2 = Vector<2>;
using Vector3 = Vector<3>;
using Vector6 = Vector<6>;
using Matrix1 = Matrix<1>;
using Matrix2 = Matrix<2>;
using Matrix3 = Matrix<3>;
using Matrix6 = Matrix<6>;

/// Durations: a floating-point second for physics, integer nanoseconds for clocks.
using Seconds = std::chrono::duration<double>;
using Nanoseconds = std::chrono::nanoseconds;

/// Joint-space state of an N-DOF device: positions [rad or m] and velocities.
template <int N>
struct JointState {
  Vector<N> position = Vector<N>::Zero();
  Vector<N> velocity = Vector<N>::Zero();
};

/// Task-space (Cartesian) state of the handle in the world frame.
template <int N>
struct TaskState {
  Vector<N> position = Vector<N>::Zero();  // m
  Vector<N> velocity = Vector<N>::Zero();  // m/s
};

/// Seconds as a double from any std::chrono duration.
template <class Rep, class Period>
constexpr double to_seconds(std::chrono::duration<Rep, Period> d) noexcept {
  return std::chrono::duration_cast<Seconds>(d).count();
}

}  // namespace backdrive
