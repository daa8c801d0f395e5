#pragma once
// The robot-model contract. A model is an immutable parameter struct M with
//   static constexpr int kDof;       // actuated joints
//   static constexpr int kTaskDim;   // handle coordinates in the world frame
// and pure, noexcept, allocation-free free functions found by ADL:
//   Vector<kTaskDim>          forward_kinematics(const M&, const Vector<kDof>& q)
//   IkResult<kDof>            inverse_kinematics(const M&, const Vector<kTaskDim>& x)
//   Matrix<kTaskDim, kDof>    jacobian(const M&, q)
//   Matrix<kTaskDim, kDof>    jacobian_dot(const M&, q, qd)
//   Matrix<kDof>              mass_matrix(const M&, q)
//   Matrix<kDof>              coriolis_matrix(const M&, q, qd)   // C with C(q,qd)·qd the Coriolis vector
//   Vector<kDof>              coriolis(const M&, q, qd)          // C(q,qd)·qd
//   Vector<kDof>              gravity(const M&, q)
//   Vector<kDof>              friction(const M&, q, qd)          // dissipative, smooth through qd = 0
//   double                    potential_energy(const M&, q)
//   SingularityInfo           singularity(const M&, q)
// plus the data member `ActuatorLimits<kDof> limits`.
// Equation of motion in joint space (000 eq. 2, 004 eq. 5):
//   B(q)·q̈ + C(q,q̇)·q̇ + friction(q,q̇) + g(q) = τ_actuator + Jᵀ(q)·F_e

#include "backdrive/types.hpp"

#include <limits>

#include <concepts>

namespace backdrive {

template <int N>
struct IkResult {
  Vector<N> q = Vector<N>::Zero();
  bool ok = false;  // false: target out of reach or at a singular pose (q then holds the nearest safe value)
};

struct SingularityInfo {
  bool singular = false;       // |det J| (or σ_min) below the model's threshold
  double measure = 0.0;        // σ_min(J) for square J, manipulability otherwise
};

template <int N>
struct ActuatorLimits {
  Vector<N> tau_continuous = Vector<N>::Zero();  // N·m (rotary) or N (linear)
  Vector<N> tau_peak = Vector<N>::Zero();
  Vector<N> q_min = Vector<N>::Constant(-1e9);
  Vector<N> q_max = Vector<N>::Constant(1e9);
  Vector<N> qd_max = Vector<N>::Constant(1e9);

  /// The torque joint i may be asked for: its peak, else its continuous rating,
  /// else (neither stated, <= 0) unbounded. The safety supervisor's torque limit
  /// and every law that scales to it use this one rule.
  double torque_bound(int i) const noexcept {
    double lim = tau_peak[i];
    if (!(lim > 0.0)) lim = tau_continuous[i];
    return lim > 0.0 ? lim : std::numeric_limits<double>::infinity();
  }
};

template <class M>
concept RobotModel = requires(const M& m, const Vector<M::kDof>& q, const Vector<M::kTaskDim>& x) {
  { M::kDof } -> std::convertible_to<int>;
  { M::kTaskDim } -> std::convertible_to<int>;
  { forward_kinematics(m, q) } -> std::convertible_to<Vector<M::kTaskDim>>;
  { jacobian(m, q) } -> std::convertible_to<Matrix<M::kTaskDim, M::kDof>>;
  { jacobian_dot(m, q, q) } -> std::convertible_to<Matrix<M::kTaskDim, M::kDof>>;
  { mass_matrix(m, q) } -> std::convertible_to<Matrix<M::kDof>>;
  { coriolis_matrix(m, q, q) } -> std::convertible_to<Matrix<M::kDof>>;
  { coriolis(m, q, q) } -> std::convertible_to<Vector<M::kDof>>;
  { gravity(m, q) } -> std::convertible_to<Vector<M::kDof>>;
  { friction(m, q, q) } -> std::convertible_to<Vector<M::kDof>>;
  { potential_energy(m, q) } -> std::convertible_to<double>;
  { singularity(m, q) } -> std::convertible_to<SingularityInfo>;
  { inverse_kinematics(m, x) } -> std::convertible_to<IkResult<M::kDof>>;
  { m.limits } -> std::convertible_to<ActuatorLimits<M::kDof>>;
};

}  // namespace backdrive
