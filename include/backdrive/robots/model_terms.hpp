#pragma once
// Combined model terms: B(q), C(q,q̇)·q̇, g(q), J(q) and the handle position
// from one pose. Core (robots/), so that the plant, the benchmarks and any
// stage that needs several terms at one q share it.
//
// Each of the plant's RK4 stages needs B(q), C(q,q̇)·q̇, g(q) and, when a force
// acts, J(q) and the handle position. Called one by one, the concept's
// functions would each redo the pose: for the general five-bar the loop
// closure and the four links' point kinematics, for the parallelogram the two
// joints' sin/cos. ModelTerms<M>::compute(m, q, qd) does that work once and
// returns the same quantities (tests/sim/test_sim_robots.cpp checks them
// against the concept's functions to 1e-12; for the parallelogram both use
// five_bar_detail::parallelogram_terms, which tests/unit/test_robot_five_bar.cpp
// checks against the general link sums). The plant uses, in order: a model's
// own ADL `dynamics_terms(m, q, qd)` (ProvidesDynamicsTerms, see plant.hpp),
// else a ModelTerms<M> specialization, else the concept's functions.
//
// Specializations here: FiveBar (MIT-MANUS) and ManusVertical.
// This header is included by robots.hpp and hal/sim/plant.hpp, so every
// translation unit sees the same choice (no ODR trouble). The specializations'
// member functions are defined in libbackdrive, beside the functions they use:
// src/robots/five_bar.cpp (ModelTerms<FiveBar>, which inlines the closed forms
// there) and src/robots/manus_vertical.cpp (ModelTerms<ManusVertical>).

#include "backdrive/robots/five_bar.hpp"
#include "backdrive/robots/manus_vertical.hpp"
#include "backdrive/robots/screw_module.hpp"
#include "backdrive/types.hpp"

#include <cmath>

namespace backdrive::robots {

template <int Dof, int TaskDim>
struct DynamicsTerms {
  Matrix<Dof> mass_matrix = Matrix<Dof>::Identity();            // B(q)
  Vector<Dof> coriolis = Vector<Dof>::Zero();                   // C(q,q̇)·q̇
  Vector<Dof> gravity = Vector<Dof>::Zero();                    // g(q)
  Matrix<TaskDim, Dof> jacobian = Matrix<TaskDim, Dof>::Zero(); // J(q)
  Vector<TaskDim> position = Vector<TaskDim>::Zero();           // forward kinematics
};

/// Primary template: no combined terms for M (the plant calls the concept's functions).
template <class M>
struct ModelTerms;

template <class M>
concept HasModelTerms = requires(const M& m, const Vector<M::kDof>& q) {
  { ModelTerms<M>::compute(m, q, q) } -> std::convertible_to<DynamicsTerms<M::kDof, M::kTaskDim>>;
};

/// Handle position and Jacobian together.
template <int Dof, int TaskDim>
struct HandleKinematics {
  Vector<TaskDim> position = Vector<TaskDim>::Zero();
  Matrix<TaskDim, Dof> jacobian = Matrix<TaskDim, Dof>::Zero();
};

template <class M>
concept HasModelKinematics = requires(const M& m, const Vector<M::kDof>& q) {
  { ModelTerms<M>::kinematics(m, q) } -> std::convertible_to<HandleKinematics<M::kDof, M::kTaskDim>>;
};

/// Optional: terms near a pose already evaluated. ModelTerms<M>::anchor(m, q₀)
/// keeps what a pose costs (a parallelogram's joint sin/cos and its inertia
/// constants); anchor(m, q, near) moves an anchor to q cheaply when q is near
/// the anchor's pose; compute(m, q, q̇, anchor) returns what compute(m, q, q̇)
/// does (to rounding) for any q, cheaper for q near the anchor. The plant
/// anchors each 1 ms step at its start and each RK4 substep from that, so the
/// forty stages of a step share one evaluation of the trigonometry.
template <class M>
concept HasAnchoredModelTerms = HasModelTerms<M> && requires(const M& m, const Vector<M::kDof>& q) {
  typename ModelTerms<M>::Anchor;
  { ModelTerms<M>::anchor(m, q) } -> std::convertible_to<typename ModelTerms<M>::Anchor>;
  { ModelTerms<M>::anchor(m, q, ModelTerms<M>::anchor(m, q)) } -> std::convertible_to<typename ModelTerms<M>::Anchor>;
  { ModelTerms<M>::compute(m, q, q, ModelTerms<M>::anchor(m, q)) } -> std::convertible_to<DynamicsTerms<M::kDof, M::kTaskDim>>;
  { ModelTerms<M>::kinematics(m, q, ModelTerms<M>::anchor(m, q)) } -> std::convertible_to<HandleKinematics<M::kDof, M::kTaskDim>>;
};

template <>
struct ModelTerms<FiveBar> {
  /// The joints' sin/cos at q₀ and the inertia constants (parallelogram); the
  /// general loop does not use them.
  struct Anchor {
    five_bar_detail::JointTrig trig;
    five_bar_detail::ParallelogramInertia inertia{};
  };
  static Anchor anchor(const FiveBar& m, const Vector2& q) noexcept;
  /// The anchor moved to q (near near's pose: the sin/cos turned, not recomputed).
  static Anchor anchor(const FiveBar& m, const Vector2& q, const Anchor& near) noexcept;
  /// kinematics(m, q), the parallelogram's sin/cos turned from the anchor's.
  static HandleKinematics<2, 2> kinematics(const FiveBar& m, const Vector2& q, const Anchor& a) noexcept;
  /// compute(m, q, q̇), the parallelogram's sin/cos turned from the anchor's.
  static DynamicsTerms<2, 2> compute(const FiveBar& m, const Vector2& q, const Vector2& qd, const Anchor& a) noexcept;

  /// The sums of mass_matrix, coriolis_matrix·q̇ and gravity over the
  /// four links (000 eq. 2), from one pose and one point-kinematics pass per link.
  static DynamicsTerms<2, 2> compute(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept;

  /// forward_kinematics and jacobian from one pose.
  static HandleKinematics<2, 2> kinematics(const FiveBar& m, const Vector2& q) noexcept;

 private:
  using RowVector2 = Eigen::Matrix<double, 1, 2>;

  static void accumulate(const PlanarBody& bd, const Matrix2& jp, const RowVector2& jpsi,
                         const Matrix2& jp_dot, const RowVector2& jpsi_dot, const Vector2& gravity_world,
                         bool has_gravity, Matrix2& b, Matrix2& c, Vector2& g) noexcept;

  static DynamicsTerms<2, 2> finish(const Matrix2& b, const Matrix2& c, const Vector2& g, const Vector2& qd,
                                    const Matrix2& jacobian, const Vector2& position) noexcept;

  /// The parallelogram (MIT-MANUS): five_bar_detail::parallelogram_terms, the
  /// closed forms of every term from one sin/cos pair per joint.
  static DynamicsTerms<2, 2> parallelogram(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept;
  static DynamicsTerms<2, 2> parallelogram(const FiveBar&, const five_bar_detail::ParallelogramTerms& p,
                                           const Vector2& qd) noexcept;
};

template <>
struct ModelTerms<ManusVertical> {
  static DynamicsTerms<3, 3> compute(const ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept;
  static HandleKinematics<3, 3> kinematics(const ManusVertical& m, const Vector3& q) noexcept;
};

}  // namespace backdrive::robots
