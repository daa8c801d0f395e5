#pragma once
// Model-independent checks for any RobotModel: finite differences of the
// kinematics and of the Lagrangian, and a frictionless energy integration.

#include "backdrive/robots/model.hpp"

#include <Eigen/LU>

#include <cmath>
#include <filesystem>
#include <string>

namespace backdrive::test {

inline std::filesystem::path robots_dir() {
  return std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots";
}
inline std::filesystem::path test_robots_dir() {
  return std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "tests" / "data" / "robots";
}

/// ∂x/∂q by central differences.
template <RobotModel M>
Matrix<M::kTaskDim, M::kDof> jacobian_fd(const M& m, const Vector<M::kDof>& q, double h = 1e-6) {
  Matrix<M::kTaskDim, M::kDof> j;
  for (int i = 0; i < M::kDof; ++i) {
    Vector<M::kDof> dq = Vector<M::kDof>::Zero();
    dq[i] = h;
    j.col(i) = (forward_kinematics(m, Vector<M::kDof>(q + dq)) -
                forward_kinematics(m, Vector<M::kDof>(q - dq))) /
               (2 * h);
  }
  return j;
}

/// J̇ = d/dt J(q + t q̇) at t = 0.
template <RobotModel M>
Matrix<M::kTaskDim, M::kDof> jacobian_dot_fd(const M& m, const Vector<M::kDof>& q,
                                             const Vector<M::kDof>& qd, double h = 1e-6) {
  return (jacobian(m, Vector<M::kDof>(q + h * qd)) - jacobian(m, Vector<M::kDof>(q - h * qd))) /
         (2 * h);
}

/// Ḃ along q̇.
template <RobotModel M>
Matrix<M::kDof> mass_matrix_dot_fd(const M& m, const Vector<M::kDof>& q, const Vector<M::kDof>& qd,
                                   double h = 1e-6) {
  return (mass_matrix(m, Vector<M::kDof>(q + h * qd)) -
          mass_matrix(m, Vector<M::kDof>(q - h * qd))) /
         (2 * h);
}

/// The Coriolis/centrifugal vector straight from the Lagrangian:
///   c = d/dt(∂T/∂q̇) − ∂T/∂q at q̈ = 0 = Ḃq̇ − ½ ∂(q̇ᵀBq̇)/∂q.
template <RobotModel M>
Vector<M::kDof> coriolis_lagrange_fd(const M& m, const Vector<M::kDof>& q,
                                     const Vector<M::kDof>& qd, double h = 1e-6) {
  Vector<M::kDof> dT;
  for (int i = 0; i < M::kDof; ++i) {
    Vector<M::kDof> dq = Vector<M::kDof>::Zero();
    dq[i] = h;
    const double tp = qd.dot(mass_matrix(m, Vector<M::kDof>(q + dq)) * qd);
    const double tm = qd.dot(mass_matrix(m, Vector<M::kDof>(q - dq)) * qd);
    dT[i] = 0.5 * (tp - tm) / (2 * h);
  }
  return mass_matrix_dot_fd(m, q, qd, h) * qd - dT;
}

/// ∂V/∂q.
template <RobotModel M>
Vector<M::kDof> gravity_fd(const M& m, const Vector<M::kDof>& q, double h = 1e-6) {
  Vector<M::kDof> g;
  for (int i = 0; i < M::kDof; ++i) {
    Vector<M::kDof> dq = Vector<M::kDof>::Zero();
    dq[i] = h;
    g[i] = (potential_energy(m, Vector<M::kDof>(q + dq)) -
            potential_energy(m, Vector<M::kDof>(q - dq))) /
           (2 * h);
  }
  return g;
}

template <RobotModel M>
double total_energy(const M& m, const Vector<M::kDof>& q, const Vector<M::kDof>& qd) {
  return 0.5 * qd.dot(mass_matrix(m, q) * qd) + potential_energy(m, q);
}

/// q̈ of the unforced model with friction left out: B q̈ = −C q̇ − g.
template <RobotModel M>
Vector<M::kDof> free_acceleration(const M& m, const Vector<M::kDof>& q, const Vector<M::kDof>& qd) {
  return mass_matrix(m, q).lu().solve(-coriolis(m, q, qd) - gravity(m, q));
}

struct EnergyRun {
  double e0 = 0.0;
  double max_abs_drift = 0.0;
  double max_kinetic = 0.0;
  bool stayed_regular = true;  // no singular pose met on the way
};

/// Classical RK4 on the frictionless, unforced dynamics.
template <RobotModel M>
EnergyRun integrate_energy(const M& m, Vector<M::kDof> q, Vector<M::kDof> qd, double duration,
                           double dt) {
  using V = Vector<M::kDof>;
  EnergyRun run;
  run.e0 = total_energy(m, q, qd);
  const int steps = static_cast<int>(std::lround(duration / dt));
  for (int k = 0; k < steps; ++k) {
    const V a1 = free_acceleration(m, q, qd);
    const V q2 = q + 0.5 * dt * qd, v2 = qd + 0.5 * dt * a1;
    const V a2 = free_acceleration(m, q2, v2);
    const V q3 = q + 0.5 * dt * v2, v3 = qd + 0.5 * dt * a2;
    const V a3 = free_acceleration(m, q3, v3);
    const V q4 = q + dt * v3, v4 = qd + dt * a3;
    const V a4 = free_acceleration(m, q4, v4);
    q += dt / 6.0 * (qd + 2 * v2 + 2 * v3 + v4);
    qd += dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4);
    const double e = total_energy(m, q, qd);
    run.max_abs_drift = std::max(run.max_abs_drift, std::abs(e - run.e0));
    run.max_kinetic = std::max(run.max_kinetic, 0.5 * qd.dot(mass_matrix(m, q) * qd));
    run.stayed_regular = run.stayed_regular && !singularity(m, q).singular;
  }
  return run;
}

}  // namespace backdrive::test
