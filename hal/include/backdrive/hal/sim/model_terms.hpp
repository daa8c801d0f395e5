#pragma once
// Combined dynamics terms for the plant's RK4 stages.
//
// Each RK4 stage needs B(q), C(q,q̇)·q̇, g(q) and, when a force acts, J(q) and
// the handle position. Called one by one, the concept's functions of the
// five-bar each redo the pose (loop closure, a dozen sin/cos) and the four
// links' point kinematics. ModelTerms<M>::compute(m, q, qd) does that work
// once and returns the same quantities (tests/sim/test_sim_robots.cpp checks
// them against the concept's functions to 1e-12). The plant uses, in order:
// a model's own ADL `dynamics_terms(m, q, qd)` (ProvidesDynamicsTerms, see
// plant.hpp), else a ModelTerms<M> specialization, else the concept's functions.
//
// Specializations here: robots::FiveBar (MIT-MANUS) and robots::ManusVertical.
// This header is included by plant.hpp, so every translation unit sees the
// same choice (no ODR trouble).

#include "backdrive/robots/five_bar.hpp"
#include "backdrive/robots/manus_vertical.hpp"
#include "backdrive/robots/screw_module.hpp"
#include "backdrive/types.hpp"

namespace backdrive::hal::sim {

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

template <>
struct ModelTerms<robots::FiveBar> {
  /// The sums of robots::mass_matrix, coriolis_matrix·q̇ and gravity over the
  /// four links (000 eq. 2), from one pose and one point-kinematics pass per link.
  static DynamicsTerms<2, 2> compute(const robots::FiveBar& m, const Vector2& q, const Vector2& qd) noexcept {
    namespace fb = robots::five_bar_detail;
    const fb::Pose p = fb::pose(m, q);
    const Matrix2 a_dot = fb::dphi_dq_dot(m, p, qd);
    const bool has_gravity = !m.gravity_world.isZero(0.0);
    Matrix2 b = m.rotor_inertia.asDiagonal();
    Matrix2 c = Matrix2::Zero();
    Vector2 g = Vector2::Zero();
    for (int link = 0; link < 4; ++link) {
      const robots::PlanarBody& bd = fb::body(m, link);
      // jp and jpsi do not depend on q̇: the same as mass_matrix's (q̇ = 0) pass
      const fb::PointKinematics k = fb::point_kinematics(m, p, link, bd.com, qd, a_dot);
      b.noalias() += bd.mass * k.jp.transpose() * k.jp;
      b.noalias() += bd.inertia_com * k.jpsi.transpose() * k.jpsi;
      c.noalias() += bd.mass * k.jp.transpose() * k.jp_dot;
      c.noalias() += bd.inertia_com * k.jpsi.transpose() * k.jpsi_dot;
      if (has_gravity) g.noalias() -= bd.mass * k.jp.transpose() * m.gravity_world;
    }
    const fb::PointKinematics h = fb::point_kinematics(m, p, 2, m.handle, Vector2::Zero(), Matrix2::Zero());
    DynamicsTerms<2, 2> t;
    t.mass_matrix = b;
    t.coriolis = c * qd;
    t.gravity = g;
    t.jacobian = h.jp;
    t.position = h.position;
    return t;
  }
};

template <>
struct ModelTerms<robots::ManusVertical> {
  static DynamicsTerms<3, 3> compute(const robots::ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept {
    const Vector2 qp = q.head<2>(), qdp = qd.head<2>();
    const Vector1 qz = q.tail<1>(), qdz = qd.tail<1>();
    const DynamicsTerms<2, 2> p = ModelTerms<robots::FiveBar>::compute(m.planar, qp, qdp);
    DynamicsTerms<3, 3> t;
    t.mass_matrix.setZero();
    t.mass_matrix.topLeftCorner<2, 2>() = p.mass_matrix;
    t.mass_matrix(2, 2) = mass_matrix(m.vertical, qz)(0, 0);
    t.coriolis << p.coriolis, coriolis(m.vertical, qz, qdz)(0);
    t.gravity << p.gravity, gravity(m.vertical, qz)(0);
    t.jacobian.setZero();
    t.jacobian.topLeftCorner<2, 2>() = p.jacobian;
    t.jacobian(2, 2) = jacobian(m.vertical, qz)(0, 0);
    t.position << p.position, forward_kinematics(m.vertical, qz)(0);
    return t;
  }
};

}  // namespace backdrive::hal::sim
