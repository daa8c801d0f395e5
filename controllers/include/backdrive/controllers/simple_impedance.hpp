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
#include "backdrive/robots/shipped.hpp"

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

    /// Throws ConfigError naming the file, the field and the allowed range.
    void validate(const std::string& file = kParamsInCode) const {
      detail::check_range_each<kTask>(stiffness, file, "controller.simple.stiffness", 0.0, 1e6);
      detail::check_range_each<kTask>(damping, file, "controller.simple.damping", 0.0, 1e5);
    }
    static Params from_config(const ControllerConfig& cfg) {
      const config::YamlSection s = cfg.law("simple");
      s.allow_only({"stiffness", "damping", "gravity_compensation"});
      Params p;
      p.stiffness = detail::read_vector<kTask>(s, "stiffness", p.stiffness);
      p.damping = detail::read_vector<kTask>(s, "damping", p.damping);
      p.gravity_compensation = s.boolean_or("gravity_compensation", p.gravity_compensation);
      p.validate(cfg.file);
      return p;
    }
  };

  CartesianImpedance(const M& model, const Params& params) : model_(model), params_(params) {
    params_.validate();
  }

  void reset(const Input&) noexcept override {}

  Output update(const Input& in) noexcept override {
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

/// Joint-space simple impedance, 000 eq. (3) as printed. The joint reference
/// Θ₀ is the inverse kinematics of in.x_ref (Θ̇₀ = J⁻¹ẋ₀). When the reference
/// has no inverse kinematics (out of reach, singular) the law raises
/// kFaultIkFailed and holds the last joint reference it could compute (the
/// safety stage then enters safe mode); it never silently drops its stiffness.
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
    void validate(const std::string& file = kParamsInCode) const {
      detail::check_range_each<kDof>(stiffness, file, "controller.joint.stiffness", 0.0, 1e6);
      detail::check_range_each<kDof>(damping, file, "controller.joint.damping", 0.0, 1e5);
    }
    static Params from_config(const ControllerConfig& cfg) {
      const config::YamlSection s = cfg.law("joint");
      s.allow_only({"stiffness", "damping", "gravity_compensation"});
      Params p;
      p.stiffness = detail::read_vector<kDof>(s, "stiffness", p.stiffness);
      p.damping = detail::read_vector<kDof>(s, "damping", p.damping);
      p.gravity_compensation = s.boolean_or("gravity_compensation", p.gravity_compensation);
      p.validate(cfg.file);
      return p;
    }
  };

  JointImpedance(const M& model, const Params& params) : model_(model), params_(params) {
    params_.validate();
  }
  void reset(const Input& first) noexcept override {
    q_ref_last_ = first.joint.position;
    have_ref_ = first.joint.position.allFinite();
  }

  Output update(const Input& in) noexcept override {
    Output out;
    const auto ik = inverse_kinematics(model_, in.x_ref);
    Vector<kDof> qd_ref = Vector<kDof>::Zero();
    if (ik.ok) {
      q_ref_last_ = ik.q;
      have_ref_ = true;
      if (!singularity(model_, ik.q).singular) {
        if constexpr (kDof == M::kTaskDim && kDof <= 4) {
          qd_ref = jacobian(model_, ik.q).inverse() * in.xd_ref;  // closed-form fixed-size inverse
        } else {
          qd_ref = jacobian(model_, ik.q).completeOrthogonalDecomposition().solve(in.xd_ref);
        }
      }
    } else {
      out.fault_bits |= kFaultIkFailed;
    }
    const Vector<kDof> q_ref = have_ref_ ? q_ref_last_ : in.joint.position;
    out.tau_joint = params_.stiffness.cwiseProduct(q_ref - in.joint.position) +   // 000 eq. (3)
                    params_.damping.cwiseProduct(qd_ref - in.joint.velocity);
    if (params_.gravity_compensation) out.tau_joint += gravity(model_, in.joint.position);
    out.x_ref = in.x_ref;
    return out;
  }

  const Params& params() const noexcept { return params_; }

 private:
  M model_;
  Params params_;
  Vector<kDof> q_ref_last_ = Vector<kDof>::Zero();
  bool have_ref_ = false;
};

/// The laws' entries in the factory's table (laws.hpp).
struct SimpleImpedanceLaw {
  static constexpr const char* kName = "simple";
  static constexpr const char* kDescription = "Cartesian simple impedance, tau = J^T (K (x0 - x) + B (xd0 - xd)) [+ g] (000 eq. 3)";
  template <RobotModel M>
  using Type = CartesianImpedance<M>;
};
struct JointImpedanceLaw {
  static constexpr const char* kName = "joint";
  static constexpr const char* kDescription = "joint-space simple impedance to the inverse kinematics of the reference (000 eq. 3)";
  template <RobotModel M>
  using Type = JointImpedance<M>;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_CONTROLLERS_INSTANCES_SIMPLE_IMPEDANCE(EXT, M) EXT template class CartesianImpedance<M>; EXT template class JointImpedance<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_CONTROLLERS_INSTANCES_SIMPLE_IMPEDANCE, extern)

}  // namespace backdrive::controllers
