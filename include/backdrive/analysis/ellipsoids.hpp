#pragma once
// Inertia and acceleration ellipsoids of paper 004, section III.
//
//   Λ_v⁻¹ = J B⁻¹ Jᵀ                                        004 eq. (8)
//   uᵀ Λ_v u = 1: principal axes along the eigenvectors of Λ_v,
//                 half-lengths 1/√λ(Λ_v)                     004 eq. (9)
//   −τ_bound ≤ τ ≤ τ_bound                                   004 eq. (12)
//   E_v = N Jᵀ Λ_v,  N = diag(1/τ_bound,i)                   004 eq. (15)
//
// ‖·‖ is the spectral norm (largest singular value) and κ(·) = σ_max/σ_min.
// The largest acceleration under the torque box is evaluated at rest
// (θ = 0, so the velocity terms of eq. (13) vanish) and without gravity
// (N g = 0 in eq. (14): the planar robots are gravity-compensated by
// construction). In a unit direction u the handle can accelerate at most
//   a(u) = 1 / ‖E_v u‖_∞
// (the first actuator to saturate). The best direction maximises a(u): it
// points to the farthest vertex of the polytope {a : ‖E_v a‖_∞ ≤ 1}. The worst
// direction minimises it: a_worst = 1 / max_i ‖row_i(E_v)‖₂, which is also the
// radius of the largest acceleration circle whose torque ellipse (eq. 16) still
// fits inside the square of torque bounds (the "tangency" condition of 004
// section IV.B).
//
// Everything here is generic over the Jacobian and the joint-space mass matrix
// (any Dof ≥ TaskDim), noexcept, allocation-free and uses fixed-size Eigen
// types. A singular configuration (J losing rank, or B not positive definite)
// is reported through `singular`; the metrics are then +∞ (norms, condition
// numbers) and 0 (accelerations), never NaN.

#include "backdrive/robots/model.hpp"
#include "backdrive/types.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <bit>
#include <cmath>
#include <limits>

namespace backdrive::analysis {

/// Relative threshold below which Λ_v⁻¹ (or J) counts as rank-deficient.
inline constexpr double kSingularTolerance = 1e-10;

template <int TaskDim, int Dof>
struct EllipsoidMetrics {
  static_assert(TaskDim >= 1 && Dof >= TaskDim, "the analysis needs Dof >= TaskDim");
  static_assert(Dof <= 16, "vertex enumeration is meant for small Dof");

  bool singular = true;  ///< J rank-deficient or B not positive definite at this q

  Matrix<TaskDim> lambda = Matrix<TaskDim>::Zero();  ///< Λ_v [kg], 004 eq. (8)
  /// Eigenvalues of Λ_v in ascending order [kg] and their unit eigenvectors (columns).
  /// The inertia ellipse (eq. 9) has half-axis 1/√λ_i along column i: the minor axis
  /// (largest λ) is the direction of largest inertia.
  Vector<TaskDim> lambda_eigenvalues = Vector<TaskDim>::Zero();
  Matrix<TaskDim> lambda_eigenvectors = Matrix<TaskDim>::Identity();
  double lambda_norm = std::numeric_limits<double>::infinity();  ///< ‖Λ_v‖ [kg]
  double lambda_cond = std::numeric_limits<double>::infinity();  ///< κ(Λ_v)

  Matrix<Dof, TaskDim> e = Matrix<Dof, TaskDim>::Zero();  ///< E_v [s²/m], 004 eq. (15)
  double e_norm = std::numeric_limits<double>::infinity();   ///< ‖E_v‖ [s²/m]
  double e_cond = std::numeric_limits<double>::infinity();   ///< κ(E_v)

  /// Largest handle acceleration [m/s²] under the torque box (eq. 12), in the
  /// best and in the worst direction, and those unit directions.
  double a_max_best = 0.0;
  double a_max_worst = 0.0;
  Vector<TaskDim> best_direction = Vector<TaskDim>::Zero();
  Vector<TaskDim> worst_direction = Vector<TaskDim>::Zero();
};

namespace detail {

/// Farthest vertex of {a : ‖E a‖_∞ ≤ 1} (bounded when E has full column rank).
/// Every vertex makes TaskDim rows of E active at ±1; enumerate them.
template <int TaskDim, int Dof>
Vector<TaskDim> farthest_box_vertex(const Matrix<Dof, TaskDim>& e) noexcept {
  Vector<TaskDim> best = Vector<TaskDim>::Zero();
  double best_norm = 0.0;
  Matrix<TaskDim> es;
  Vector<TaskDim> rhs;
  for (unsigned mask = 0; mask < (1u << Dof); ++mask) {
    if (std::popcount(mask) != TaskDim) continue;
    int r = 0;
    for (int i = 0; i < Dof; ++i) {
      if ((mask >> i) & 1u) es.row(r++) = e.row(i);
    }
    const Eigen::FullPivLU<Matrix<TaskDim>> lu(es);
    if (!lu.isInvertible()) continue;
    for (unsigned signs = 0; signs < (1u << TaskDim); ++signs) {
      for (int k = 0; k < TaskDim; ++k) rhs(k) = ((signs >> k) & 1u) ? 1.0 : -1.0;
      const Vector<TaskDim> a = lu.solve(rhs);
      if (!a.allFinite()) continue;
      if ((e * a).cwiseAbs().maxCoeff() > 1.0 + 1e-9) continue;  // outside the box
      const double n = a.norm();
      if (n > best_norm) {
        best_norm = n;
        best = a;
      }
    }
  }
  return best;
}

}  // namespace detail

/// Ellipsoid metrics of one configuration from its Jacobian J (TaskDim × Dof),
/// its joint-space mass matrix B (Dof × Dof) and the per-actuator bound τ_bound
/// (N·m for rotary, N for linear joints; every entry must be > 0).
template <int TaskDim, int Dof>
EllipsoidMetrics<TaskDim, Dof> ellipsoid_metrics(const Matrix<TaskDim, Dof>& j, const Matrix<Dof>& b,
                                                 const Vector<Dof>& tau_bound) noexcept {
  EllipsoidMetrics<TaskDim, Dof> out;
  if (!j.allFinite() || !b.allFinite() || !tau_bound.allFinite() || (tau_bound.array() <= 0.0).any()) {
    return out;
  }
  const Eigen::LLT<Matrix<Dof>> llt(0.5 * (b + b.transpose()));
  if (llt.info() != Eigen::Success) return out;  // B not positive definite

  // 004 eq. (8): Λ_v⁻¹ = J B⁻¹ Jᵀ.
  const Matrix<Dof, TaskDim> binv_jt = llt.solve(j.transpose());
  Matrix<TaskDim> lambda_inv = j * binv_jt;
  lambda_inv = 0.5 * (lambda_inv + lambda_inv.transpose()).eval();
  const Eigen::SelfAdjointEigenSolver<Matrix<TaskDim>> eig(lambda_inv);
  if (eig.info() != Eigen::Success) return out;
  const Vector<TaskDim> mu = eig.eigenvalues();  // ascending, eigenvalues of Λ_v⁻¹
  const double mu_max = mu(TaskDim - 1);
  const double mu_min = mu(0);
  if (!(mu_max > 0.0) || !std::isfinite(mu_max) || mu_min <= kSingularTolerance * mu_max) return out;

  // Λ_v = V diag(1/μ) Vᵀ; its eigenvalues ascending are 1/μ in reverse order.
  const Matrix<TaskDim> v = eig.eigenvectors();
  out.lambda = v * mu.cwiseInverse().asDiagonal() * v.transpose();
  for (int i = 0; i < TaskDim; ++i) {
    out.lambda_eigenvalues(i) = 1.0 / mu(TaskDim - 1 - i);
    out.lambda_eigenvectors.col(i) = v.col(TaskDim - 1 - i);
  }
  out.lambda_norm = 1.0 / mu_min;
  out.lambda_cond = mu_max / mu_min;

  // 004 eq. (15): E_v = N Jᵀ Λ_v with N = diag(1/τ_bound).
  out.e = tau_bound.cwiseInverse().asDiagonal() * j.transpose() * out.lambda;
  double s_max = 0.0;
  double s_min = 0.0;
  if constexpr (TaskDim == 1) {
    s_max = s_min = out.e.norm();  // one column: its norm is the only singular value
  } else {
    const Eigen::JacobiSVD<Matrix<Dof, TaskDim>> svd(out.e);
    const auto& s = svd.singularValues();  // descending
    s_max = s(0);
    s_min = s(TaskDim - 1);
  }
  if (!(s_max > 0.0) || s_min <= kSingularTolerance * s_max) {
    out = EllipsoidMetrics<TaskDim, Dof>{};
    return out;
  }
  out.e_norm = s_max;
  out.e_cond = s_max / s_min;

  // 004 eq. (12) at rest: worst direction = the row of E_v with the largest norm.
  int worst_row = 0;
  const double worst_row_norm = out.e.rowwise().norm().maxCoeff(&worst_row);
  out.a_max_worst = 1.0 / worst_row_norm;
  out.worst_direction = out.e.row(worst_row).transpose() / worst_row_norm;
  const Vector<TaskDim> vertex = detail::farthest_box_vertex<TaskDim, Dof>(out.e);
  out.a_max_best = vertex.norm();
  if (out.a_max_best > 0.0) out.best_direction = vertex / out.a_max_best;
  out.singular = false;
  return out;
}

/// The same metrics for a robot model at joint configuration q.
template <RobotModel M>
EllipsoidMetrics<M::kTaskDim, M::kDof> ellipsoid_metrics(const M& model, const Vector<M::kDof>& q,
                                                         const Vector<M::kDof>& tau_bound) noexcept {
  return ellipsoid_metrics<M::kTaskDim, M::kDof>(jacobian(model, q), mass_matrix(model, q), tau_bound);
}

}  // namespace backdrive::analysis
