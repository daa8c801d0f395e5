#pragma once
// The simulated plant: one rigid-body plant for every RobotModel.
//
// Equation of motion (000 eq. 2, 004 eq. 5), with the plant's own parameters
// (which may differ from the controller's model, as a real robot does):
//   s·B(q)·q̈ + s·C(q,q̇)·q̇ + f_p(q,q̇) + s·γ·g(q) = τ_motor + Jᵀ(q)·F_env
// where s = mass_scale, γ = gravity_scale and the plant friction is
//   f_p = friction_scale·friction(q,q̇) + b_extra∘q̇ + c_extra∘tanh(q̇/v_c).
//
// Actuators: the commanded torque is saturated at ±tau_max, then passes the
// first-order current (torque) loop of integrator.hpp (solved exactly inside
// each substep), so τ_motor lags the command (63 % after T).
//
// Friction of the plant (it may have another shape than the model's):
//   f_p = friction_scale·friction(q,q̇) + b_extra∘q̇ + c_extra∘tanh(q̇/v_c)
//         + s_extra∘tanh(q̇/v_c)∘exp(−(q̇/v_s)²)      (Stribeck: static above Coulomb)
//
// Integration: rk4_step (integrator.hpp) on (q, q̇) plus the three work integrals, at a
// fixed internal rate (substeps per step = ceil(dt·rate), every substep of
// equal length dt/substeps). F_env is held constant over one step(F) call; the
// environment-coupled overload step(τ, env, t, dt) re-evaluates the
// environment at the start of every substep (zero-order hold at the internal
// rate) for environments with their own state, and at every RK4 stage for
// stateless ones (wall, scripted hand), which keeps stiff contacts (100 kN/m
// walls, the 20 kN/m scripted hand) energy-consistent.
//
// Real-time: step(), state(), handle(), energies are noexcept and allocate
// nothing (fixed-size Eigen only).

#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/hal/sim/integrator.hpp"
#include "backdrive/robots/friction.hpp"
#include "backdrive/robots/model_terms.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"
#include "backdrive/types.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <concepts>
#include <limits>

namespace backdrive::hal::sim {

namespace detail {
// The model's potential energy, found by ADL (Plant's member of the same name hides it).
template <class M, class Q>
double model_potential_energy(const M& m, const Q& q) noexcept {
  return potential_energy(m, q);
}
}  // namespace detail

/// Optional fast path. A model may provide, found by ADL,
///   T dynamics_terms(const M&, const Vector<kDof>& q, const Vector<kDof>& qd) noexcept
/// returning a struct with members mass_matrix (B(q)), coriolis (C(q,q̇)·q̇),
/// gravity (g(q)), jacobian (J(q)) and position (forward kinematics), computed
/// together so that shared work (a five-bar's loop closure) is done once per
/// RK4 stage instead of once per function. Without it the plant calls the
/// concept's functions one by one; the results must be the same.
template <class M>
concept ProvidesDynamicsTerms = requires(const M& m, const Vector<M::kDof>& q) {
  { dynamics_terms(m, q, q).mass_matrix } -> std::convertible_to<Matrix<M::kDof>>;
  { dynamics_terms(m, q, q).coriolis } -> std::convertible_to<Vector<M::kDof>>;
  { dynamics_terms(m, q, q).gravity } -> std::convertible_to<Vector<M::kDof>>;
  { dynamics_terms(m, q, q).jacobian } -> std::convertible_to<Matrix<M::kTaskDim, M::kDof>>;
  { dynamics_terms(m, q, q).position } -> std::convertible_to<Vector<M::kTaskDim>>;
};

template <int Dof>
struct PlantParams {
  /// Internal integration rate [Hz]; at least 10 kHz is the project's rule.
  double internal_rate_hz = 10000.0;
  /// First-order current loop time constant T [s]; 0 = ideal (τ_motor = command).
  double current_loop_time_constant_s = 0.0005;
  /// Torque saturation [N·m or N] per joint. A negative entry means "take the
  /// model's limits.tau_peak"; +inf (or a model tau_peak <= 0) means unlimited.
  Vector<Dof> tau_max = Vector<Dof>::Constant(-1.0);
  /// Scales every inertial term (B, C, g): a heavier or lighter robot than modelled.
  double mass_scale = 1.0;
  /// Scales gravity only (1 = as modelled, 0 = gravity-free plant).
  double gravity_scale = 1.0;
  /// Scales the model's own friction (0 = frictionless plant).
  double friction_scale = 1.0;
  /// Extra viscous friction [N·m·s/rad or N·s/m] per joint.
  Vector<Dof> extra_viscous = Vector<Dof>::Zero();
  /// Extra Coulomb friction [N·m or N] per joint, smoothed by tanh(q̇/v_c).
  Vector<Dof> extra_coulomb = Vector<Dof>::Zero();
  double coulomb_velocity_scale = 1e-3;  // v_c [rad/s or m/s]
  /// Extra static (Stribeck) friction above Coulomb [N·m or N] per joint, decaying as exp(−(q̇/v_s)²).
  Vector<Dof> extra_stribeck = Vector<Dof>::Zero();
  double stribeck_velocity = 0.02;  // v_s [rad/s or m/s]
  /// End stops at the model's joint limits [q_min, q_max]: beyond a limit by d
  /// the stop pushes back with max(0, k·d − b·ḋ) (it only pushes). 0 = no stop.
  Vector<Dof> joint_stop_stiffness = Vector<Dof>::Zero();  // N·m/rad or N/m
  Vector<Dof> joint_stop_damping = Vector<Dof>::Zero();    // N·m·s/rad or N·s/m
};

/// Work integrals since reset() [J]: the energy balance of the plant is
///   E(t) − E(0) = motor − dissipated + environment.
struct PlantWork {
  double motor = 0.0;        // ∫ τ_motorᵀ q̇ dt
  double environment = 0.0;  // ∫ (Jᵀ F_env)ᵀ q̇ dt = ∫ F_envᵀ ẋ dt
  double dissipated = 0.0;   // ∫ f_pᵀ q̇ dt + the end stops' damping losses (>= 0)
};

template <RobotModel M>
class Plant {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTaskDim = M::kTaskDim;
  using VecQ = Vector<kDof>;
  using VecX = Vector<kTaskDim>;

  Plant(const M& model, const PlantParams<kDof>& params)
      : model_(model), params_(params), current_(params.current_loop_time_constant_s) {
    for (int i = 0; i < kDof; ++i) {
      double lim = params_.tau_max(i);
      if (!(lim >= 0.0)) lim = model_.limits.tau_peak(i);  // negative or NaN: the model's
      if (!(lim > 0.0)) lim = std::numeric_limits<double>::infinity();
      tau_max_(i) = lim;
    }
    if (!(params_.internal_rate_hz > 0.0)) params_.internal_rate_hz = 10000.0;
    if (!(params_.coulomb_velocity_scale > 0.0)) params_.coulomb_velocity_scale = 1e-3;
    if (!(params_.stribeck_velocity > 0.0)) params_.stribeck_velocity = 0.02;
    inv_coulomb_velocity_ = 1.0 / params_.coulomb_velocity_scale;
    inv_stribeck_velocity_ = 1.0 / params_.stribeck_velocity;
    reset(JointState<kDof>{});
  }

  /// Puts the plant at `initial` with zero motor torque and zero work integrals.
  void reset(const JointState<kDof>& initial) noexcept {
    state_ = initial;
    current_.reset();
    work_ = PlantWork{};
    last_force_env_world_ = VecX::Zero();
    time_ = 0.0;
  }

  /// Advances by dt [s] with the command held and F_env (world frame, the
  /// force the environment applies to the handle) held constant.
  void step(const VecQ& tau_command, const VecX& force_env_world, double dt) noexcept {
    if (!(dt > 0.0)) return;
    const int n = substeps(dt);
    const double h = dt / n;
    set_command(tau_command);
    last_force_env_world_ = force_env_world;
    const ConstantForce f{force_env_world, force_env_world.isZero(0.0)};
    const Anchor a = AnchorOf<M>::at(model_, state_.position);
    for (int i = 0; i < n; ++i) substep(f, time_, h, AnchorOf<M>::at(model_, state_.position, a));
  }

  /// Advances by dt [s] coupled to `env`; t0 is the time at the start of the
  /// step. A stateless environment (env.stateless(): free space, wall, scripted
  /// hand) is evaluated at every RK4 stage, so the coupling is part of the
  /// 4th-order integration and stiff contacts neither gain nor lose energy;
  /// an environment with its own state (passive arm, patient) is asked once at
  /// the start of every substep (zero-order hold at the internal rate).
  template <int TaskDim>
  void step(const VecQ& tau_command, Environment<TaskDim>& env, double t0, double dt) noexcept {
    static_assert(TaskDim == kTaskDim, "environment and model task dimensions differ");
    if (!(dt > 0.0)) return;
    const int n = substeps(dt);
    const double h = dt / n;
    set_command(tau_command);
    const Anchor a = AnchorOf<M>::at(model_, state_.position);
    if (env.exerts_no_force()) {
      const ConstantForce f{VecX::Zero(), true};
      for (int i = 0; i < n; ++i) substep(f, t0 + i * h, h, AnchorOf<M>::at(model_, state_.position, a));
      last_force_env_world_ = VecX::Zero();
    } else if (env.stateless()) {
      const StageEnvironment<TaskDim> f{env};
      for (int i = 0; i < n; ++i) substep(f, t0 + i * h, h, AnchorOf<M>::at(model_, state_.position, a));
      last_force_env_world_ = env.force_world(t0 + dt, handle());  // at the final state
    } else {
      for (int i = 0; i < n; ++i) {
        const Anchor ai = AnchorOf<M>::at(model_, state_.position, a);
        const VecX fi = env.force_world(t0 + i * h, handle(ai));
        last_force_env_world_ = fi;
        substep(ConstantForce{fi, fi.isZero(0.0)}, t0 + i * h, h, ai);
      }
    }
  }

  /// Disabled amplifier: τ_motor drops to zero at once and commands are ignored.
  void set_amplifier_enabled(bool enabled) noexcept {
    enabled_ = enabled;
    if (!enabled_) current_.cut();
  }
  bool amplifier_enabled() const noexcept { return enabled_; }

  const JointState<kDof>& state() const noexcept { return state_; }
  /// Actual actuator torque (output of the current loop) [N·m or N].
  VecQ motor_torque() const noexcept { return current_.torque(); }
  /// Saturated command the current loop is tracking.
  VecQ saturated_command() const noexcept { return current_.target(); }
  const VecQ& torque_limit() const noexcept { return tau_max_; }
  /// Handle position (forward kinematics) and velocity J(q)·q̇, world frame.
  TaskState<kTaskDim> handle() const noexcept { return handle(AnchorOf<M>::at(model_, state_.position)); }
  /// The environment force applied during the last substep [N, world].
  const VecX& last_force_env_world() const noexcept { return last_force_env_world_; }
  /// Simulated time since reset [s].
  double time() const noexcept { return time_; }

  // --- energy bookkeeping
  double kinetic_energy() const noexcept {
    return 0.5 * params_.mass_scale * state_.velocity.dot(mass_matrix(model_, state_.position) * state_.velocity);
  }
  /// Gravity potential plus the energy in compressed end stops [J].
  double potential_energy() const noexcept {
    return params_.mass_scale * params_.gravity_scale * detail::model_potential_energy(model_, state_.position) +
           stop_energy(state_.position);
  }
  /// Energy stored in the end stops at q [J].
  double stop_energy(const VecQ& q) const noexcept {
    double e = 0.0;
    for (int i = 0; i < kDof; ++i) {
      const double d = stop_depth(q, i);
      e += 0.5 * params_.joint_stop_stiffness(i) * d * d;
    }
    return e;
  }
  double total_energy() const noexcept { return kinetic_energy() + potential_energy(); }
  const PlantWork& work() const noexcept { return work_; }

  /// Plant friction f_p(q, q̇) (model friction scaled plus the extra terms).
  VecQ plant_friction(const VecQ& q, const VecQ& qd) const noexcept {
    const bool scaled = params_.friction_scale != 0.0;
    const VecQ modelled = scaled ? friction(model_, q, qd) : VecQ::Zero();
    VecQ f;
    for (int i = 0; i < kDof; ++i) {  // in scalars (see deriv)
      double fi = scaled ? params_.friction_scale * modelled(i) : 0.0;
      fi += params_.extra_viscous(i) * qd(i);
      if (params_.extra_coulomb(i) != 0.0 || params_.extra_stribeck(i) != 0.0) {
        const double sign = robots::friction_tanh(qd(i) * inv_coulomb_velocity_);
        const double u = qd(i) * inv_stribeck_velocity_;
        // exp(−u²) < 1e-300 beyond u² = 690: the Stribeck peak has gone (and exp is not called)
        const double stribeck = params_.extra_stribeck(i) != 0.0 && u * u < 690.0 ? params_.extra_stribeck(i) * std::exp(-u * u) : 0.0;
        fi += (params_.extra_coulomb(i) + stribeck) * sign;
      }
      f(i) = fi;
    }
    return f;
  }

  int substeps(double dt) const noexcept {
    const double n = std::ceil(dt * params_.internal_rate_hz - 1e-9);
    return n < 1.0 ? 1 : static_cast<int>(n);
  }
  const M& model() const noexcept { return model_; }
  const PlantParams<kDof>& params() const noexcept { return params_; }

 private:
  struct Deriv {
    VecQ qd;
    VecQ qdd;
    double p_motor;
    double p_env;
    double p_fric;
  };

  void set_command(const VecQ& tau_command) noexcept {
    if (!enabled_) {
      current_.cut();
      return;
    }
    VecQ target;
    for (int i = 0; i < kDof; ++i) {
      double c = tau_command(i);
      if (!std::isfinite(c)) c = 0.0;  // a non-finite command never reaches the motor
      target(i) = c > tau_max_(i) ? tau_max_(i) : (c < -tau_max_(i) ? -tau_max_(i) : c);
    }
    current_.set_target(target);
  }

  // Signed end-stop penetration of joint i: q_min − q (> 0) below, q_max − q (< 0) above, else 0.
  double stop_depth(const VecQ& q, int i) const noexcept {
    if (!(params_.joint_stop_stiffness(i) > 0.0)) return 0.0;
    const double lo = model_.limits.q_min(i), hi = model_.limits.q_max(i);
    if (q(i) < lo) return lo - q(i);
    if (q(i) > hi) return hi - q(i);
    return 0.0;
  }

  // The force on the handle during a substep: held constant (ConstantForce) or
  // asked of a stateless environment at every stage (StageEnvironment).
  struct ConstantForce {
    VecX f;
    bool zero;
  };
  template <int TaskDim>
  struct StageEnvironment {
    Environment<TaskDim>& env;
  };

  // What a step's substeps and their stages share: the model's anchor
  // (robots::HasAnchoredModelTerms) at the step's start, moved to each
  // substep's start, or nothing.
  struct NoAnchor {};
  template <class Model, bool = robots::HasAnchoredModelTerms<Model> && !ProvidesDynamicsTerms<Model>>
  struct AnchorOf {
    using type = NoAnchor;
    static type at(const Model&, const VecQ&) noexcept { return {}; }
    static type at(const Model&, const VecQ&, const type&) noexcept { return {}; }
  };
  template <class Model>
  struct AnchorOf<Model, true> {
    using type = typename robots::ModelTerms<Model>::Anchor;
    static type at(const Model& m, const VecQ& q) noexcept { return robots::ModelTerms<Model>::anchor(m, q); }
    static type at(const Model& m, const VecQ& q, const type& near) noexcept {
      return robots::ModelTerms<Model>::anchor(m, q, near);
    }
  };
  using Anchor = typename AnchorOf<M>::type;

  struct Terms {
    Matrix<kDof> mass = Matrix<kDof>::Identity();
    VecQ coriolis = VecQ::Zero();
    VecQ gravity = VecQ::Zero();
    Matrix<kTaskDim, kDof> jacobian = Matrix<kTaskDim, kDof>::Zero();
    VecX position = VecX::Zero();
  };

  // Model terms at (q, q̇); the Jacobian and handle position only when `kinematics`.
  Terms terms(const VecQ& q, const VecQ& qd, bool kinematics, const Anchor& anchor) const noexcept {
    Terms t;
    if constexpr (ProvidesDynamicsTerms<M>) {
      const auto d = dynamics_terms(model_, q, qd);
      t.mass = d.mass_matrix;
      t.coriolis = d.coriolis;
      t.gravity = d.gravity;
      t.jacobian = d.jacobian;
      t.position = d.position;
      (void)kinematics;
      (void)anchor;
    } else if constexpr (robots::HasModelTerms<M>) {
      const auto d = [&] {
        if constexpr (robots::HasAnchoredModelTerms<M>) return robots::ModelTerms<M>::compute(model_, q, qd, anchor);
        else return robots::ModelTerms<M>::compute(model_, q, qd);
      }();
      t.mass = d.mass_matrix;
      t.coriolis = d.coriolis;
      t.gravity = d.gravity;
      t.jacobian = d.jacobian;
      t.position = d.position;
      (void)kinematics;
    } else {
      (void)anchor;
      t.mass = mass_matrix(model_, q);
      t.coriolis = coriolis(model_, q, qd);
      t.gravity = gravity(model_, q);
      if (kinematics) {
        t.jacobian = jacobian(model_, q);
        t.position = forward_kinematics(model_, q);
      }
    }
    return t;
  }

  VecX stage_force(const ConstantForce& f, double, const Terms&, const VecQ&) const noexcept { return f.f; }
  template <int TaskDim>
  VecX stage_force(const StageEnvironment<TaskDim>& f, double t, const Terms& tm, const VecQ& qd) const noexcept {
    TaskState<kTaskDim> x;
    x.position = tm.position;
    x.velocity = tm.jacobian * qd;
    return f.env.force_world(t, x);
  }
  static bool needs_kinematics(const ConstantForce& f) noexcept { return !f.zero; }
  template <int TaskDim>
  static bool needs_kinematics(const StageEnvironment<TaskDim>&) noexcept { return true; }

  template <class Force>
  Deriv deriv(const VecQ& q, const VecQ& qd, const VecQ& tau, const Force& force, double t,
              const Anchor& anchor) const noexcept {
    const double s = params_.mass_scale;
    const double s_gravity = s * params_.gravity_scale;
    const bool kin = needs_kinematics(force);
    const Terms tm = terms(q, qd, kin, anchor);
    const VecX f_env = stage_force(force, t, tm, qd);
    const VecQ fric = plant_friction(q, qd);
    // Coefficient by coefficient, in scalars: the model's terms arrive as
    // scalar stores, and reading them back as SSE packets would stall the
    // store-to-load forwarding on every stage (docs/performance.md). The
    // operations and their order are those of the vector form
    // rhs = τ + Jᵀf + τ_stop − s·C q̇ − f_p − s·g_s·g.
    VecQ rhs;
    double p_motor = 0.0, p_env = 0.0, p_fric = 0.0;
    double p_stop_loss = 0.0;  // power the stops dissipate (their spring part is potential)
    for (int i = 0; i < kDof; ++i) {
      double tau_env = 0.0;  // (Jᵀ f_env)_i
      if (kin) {
        tau_env = tm.jacobian(0, i) * f_env(0);
        for (int j = 1; j < kTaskDim; ++j) tau_env += tm.jacobian(j, i) * f_env(j);
      }
      double stop = 0.0;
      const double k = params_.joint_stop_stiffness(i);
      if (k > 0.0) {
        const double depth = stop_depth(q, i);  // > 0 below q_min, < 0 above q_max
        if (depth != 0.0) {
          const double b = params_.joint_stop_damping(i);
          const double spring = k * depth;  // the conservative part, signed
          stop = depth > 0.0 ? std::max(0.0, spring - b * qd(i)) : std::min(0.0, spring - b * qd(i));
          p_stop_loss -= (stop - spring) * qd(i);
        }
      }
      rhs(i) = tau(i) + tau_env + stop - s * tm.coriolis(i) - fric(i) - s_gravity * tm.gravity(i);
      p_motor += tau(i) * qd(i);
      p_env += tau_env * qd(i);
      p_fric += fric(i) * qd(i);
    }
    Deriv d;
    d.qd = qd;
    if constexpr (kDof <= 4) {
      d.qdd.noalias() = (s * tm.mass).inverse() * rhs;  // closed-form inverse of the small SPD B
    } else {
      d.qdd = (s * tm.mass).ldlt().solve(rhs);
    }
    d.p_motor = p_motor;
    d.p_env = p_env;
    d.p_fric = p_fric + p_stop_loss;
    return d;
  }

  // The handle at the present state; a model with an anchor turns its pose
  // from `anchor` (the substep's, or one taken at the present state).
  TaskState<kTaskDim> handle(const Anchor& anchor) const noexcept {
    TaskState<kTaskDim> x;
    if constexpr (robots::HasAnchoredModelTerms<M> && !ProvidesDynamicsTerms<M>) {
      const auto k = robots::ModelTerms<M>::kinematics(model_, state_.position, anchor);
      x.position = k.position;
      x.velocity = k.jacobian * state_.velocity;
    } else if constexpr (robots::HasModelKinematics<M>) {
      (void)anchor;
      const auto k = robots::ModelTerms<M>::kinematics(model_, state_.position);
      x.position = k.position;
      x.velocity = k.jacobian * state_.velocity;
    } else {
      (void)anchor;
      x.position = forward_kinematics(model_, state_.position);
      x.velocity = jacobian(model_, state_.position) * state_.velocity;
    }
    return x;
  }

  // One RK4 substep of (q, q̇) and the three work integrals from the present
  // state, the motor torque following the current loop's exact solution at the
  // stage times; `anchor` is the model's anchor there (the four stages lie
  // within h·|q̇| of it, and it was moved from the step's start, dt·|q̇| away).
  template <class Force>
  void substep(const Force& force, double t, double h, const Anchor& anchor) noexcept {
    using Z = Vector<2 * kDof + 3>;
    current_.begin(h);
    Z z;
    z.template head<kDof>() = state_.position;
    z.template segment<kDof>(kDof) = state_.velocity;
    z.template tail<3>().setZero();
    const auto f = [&](double s, const Z& y) noexcept {
      const Deriv d =
          deriv(y.template head<kDof>(), y.template segment<kDof>(kDof), current_.at(s), force, t + s, anchor);
      Z dz;
      dz.template head<kDof>() = d.qd;
      dz.template segment<kDof>(kDof) = d.qdd;
      dz[2 * kDof] = d.p_motor;
      dz[2 * kDof + 1] = d.p_env;
      dz[2 * kDof + 2] = d.p_fric;
      return dz;
    };
    z = rk4_step(z, 0.0, h, f);
    state_.position = z.template head<kDof>();
    state_.velocity = z.template segment<kDof>(kDof);
    work_.motor += z[2 * kDof];
    work_.environment += z[2 * kDof + 1];
    work_.dissipated += z[2 * kDof + 2];
    current_.finish();
    time_ += h;
  }

  M model_;
  PlantParams<kDof> params_;
  VecQ tau_max_ = VecQ::Zero();
  double inv_coulomb_velocity_ = 1e3, inv_stribeck_velocity_ = 50.0;  // 1/v_c, 1/v_s (multiplied, per stage)
  CurrentLoop<kDof> current_;
  JointState<kDof> state_;
  VecX last_force_env_world_ = VecX::Zero();
  PlantWork work_;
  double time_ = 0.0;
  bool enabled_ = true;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_HAL_INSTANCES_PLANT(EXT, M) EXT template class Plant<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_HAL_INSTANCES_PLANT, extern)

}  // namespace backdrive::hal::sim
