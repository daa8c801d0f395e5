#pragma once
// Simple impedance control (000 eq. 3).
//   joint space:     τ = K_j(Θ₀ − Θ) + B_j(Θ̇₀ − Θ̇)                 000 eq. (3)
//   Cartesian form:  τ = Jᵀ(q)·(K(x₀ − x) + B(ẋ₀ − ẋ)) [+ g(q)]   000 eq. (3), "the well-defined
//                    nonlinear transformation" that makes the endpoint stiffness configuration-free.
// With collocated sensing and actuation this law is passive for K, B ⪰ 0.

#include "backdrive/config/error.hpp"
#include "backdrive/controller.hpp"
#include "backdrive/controllers/controller_config.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/robots/model.hpp"

#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>
#include <string>

namespace backdrive::controllers {


/// Cartesian simple impedance: the endpoint feels a spring K and damper B to the virtual
/// trajectory (x₀, ẋ₀) = (in.x_ref, in.xd_ref).
template <RobotModel M>
class CartesianImpedance final : public Controller<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  using Base = Controller<kDof, kTask>;
  using typename Base::Input;
  using typename Base::Output;

  struct Params {
    Vector<kTask> stiffness = Vector<kTask>::Constant(200.0);  // N/m
    Vector<kTask> damping = Vector<kTask>::Constant(10.0);     // N·s/m
    bool gravity_compensation = true;

    /// Throws ConfigError naming the field and the allowed range.
    void validate() const {
      detail::check_range_each<kTask>(stiffness, "simple", "stiffness", 0.0, 1e6);
      detail::check_range_each<kTask>(damping, "simple", "damping", 0.0, 1e5);
    }
    static Params from_config(const ControllerConfig& cfg) {
      Params p;
      p.stiffness = detail::read_vector<kTask>(cfg, "simple", "stiffness", p.stiffness);
      p.damping = detail::read_vector<kTask>(cfg, "simple", "damping", p.damping);
      p.gravity_compensation = detail::read_scalar(cfg, "simple", "gravity_compensation", 1.0) != 0.0;
      detail::validate_for_file(p, cfg, "simple");
      return p;
    }
  };

  CartesianImpedance(const M& model, const Params& params) : model_(model), params_(params) {
    params_.validate();
  }

  void reset(const Input&) noexcept override {}

  Output update(const Input& in, Seconds /*dt*/) noexcept override {
    Output out;
    // Endpoint force of the virtual spring-damper, world frame.       000 eq. (3), Cartesian form
    const Vector<kTask> force_world =
        params_.stiffness.cwiseProduct(in.x_ref - in.task.position) +
        params_.damping.cwiseProduct(in.xd_ref - in.task.velocity);
    out.tau_joint.noalias() = jacobian(model_, in.joint.position).transpose() * force_world;
    if (params_.gravity_compensation) out.tau_joint += gravity(model_, in.joint.position);
    out.x_ref = in.x_ref;
    out.stiffness = params_.stiffness;
    return out;
  }

  const Params& params() const noexcept { return params_; }

 private:
  M model_;
  Params params_;
};

/// Joint-space simple impedance, 000 eq. (3) as printed.
template <RobotModel M>
class JointImpedance final : public Controller<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  using Base = Controller<kDof, M::kTaskDim>;
  using typename Base::Input;
  using typename Base::Output;

  struct Params {
    Vector<kDof> stiffness = Vector<kDof>::Constant(50.0);  // N·m/rad (or N/m)
    Vector<kDof> damping = Vector<kDof>::Constant(2.0);     // N·m·s/rad
    bool gravity_compensation = true;
    void validate() const {
      detail::check_range_each<kDof>(stiffness, "joint", "stiffness", 0.0, 1e6);
      detail::check_range_each<kDof>(damping, "joint", "damping", 0.0, 1e5);
    }
  };

  JointImpedance(const M& model, const Params& params) : model_(model), params_(params) {
    params_.validate();
  }
  void reset(const Input&) noexcept override {}

  /// The joint reference Θ₀ is the inverse kinematics of in.x_ref (Θ̇₀ = J⁻¹ẋ₀).
  Output update(const Input& in, Seconds) noexcept override {
    Output out;
    const auto ik = inverse_kinematics(model_, in.x_ref);
    const Vector<kDof> q_ref = ik.ok ? ik.q : in.joint.position;
    Vector<kDof> qd_ref = Vector<kDof>::Zero();
    if (ik.ok && !singularity(model_, q_ref).singular) {
      if constexpr (kDof == M::kTaskDim && kDof <= 4) {
        qd_ref = jacobian(model_, q_ref).inverse() * in.xd_ref;  // closed-form fixed-size inverse
      } else {
        qd_ref = jacobian(model_, q_ref).completeOrthogonalDecomposition().solve(in.xd_ref);
      }
    }
    out.tau_joint = params_.stiffness.cwiseProduct(q_ref - in.joint.position) +   // 000 eq. (3)
                    params_.damping.cwiseProduct(qd_ref - in.joint.velocity);
    if (params_.gravity_compensation) out.tau_joint += gravity(model_, in.joint.position);
    out.x_ref = in.x_ref;
    return out;
  }

 private:
  M model_;
  Params params_;
};

}  // namespace backdrive::controllers
