#pragma once
// The back-wall minimum-jerk channel (000 section III, eq. 8-10, Fig. 4).
//
// The task presents a point-to-point move (ControlInput::move: from, to) and,
// as its reference x₀, the move's minimum-jerk profile
// l_m(10τ³ − 15τ⁴ + 6τ⁵) (000 eq. 8 corrected: the text prints 16 for the 6);
// the law renders that reference as a moving "back wall". In the move's slot
// frame (u = (to − from)/l_m, l_m = |to − from|):
//
//   x      = (p − from)·u            the hand's axial position (0 at the start, l_m at the target)
//   e      = (p − from) − x·u        its perpendicular error (the aim)
//   x_wall = min((x₀ − from)·u, l_m) the wall, ẋ_wall = ẋ₀·u
//
//   axial force f_a (along u):
//     x < x_wall:           k_bw (x_wall − x) + b (ẋ_wall − v·u)   behind the wall: pushed forward
//     x_wall ≤ x ≤ l_m:     0                                     between wall and target: none, not even damping
//     x > l_m:              k (l_m − x) − b (v·u)                  beyond the target: held by k
//   perpendicular force:    −k e − b (v − (v·u) u)                 always: the aim
//
//   F = f_a u + F_⊥,   τ = Jᵀ(q) F [+ g(q) when gravity_compensation]
//
// 000 eq. (9)-(10) name the axes the other way round (its y is along the
// target axis, its x across it). Behind the wall 000 prints the damping as
// −b ẏ; the law damps the velocity relative to the wall's, b(ẋ_wall − v·u), so
// a passive hand carried at the wall's speed is not braked (the project's
// reading; docs/controllers/channel.md). Beyond the target 000 uses k, not k_bw.
//
// k is the aim stiffness the task asks for (MoveGuidance::aim_stiffness, the
// progressive algorithm's) when it is finite and >= 0 (clamped to the Params
// range), else Params::aim_stiffness; k_bw is constant (000: "held constant").
// Without a move (move.active false, or |to − from| <= 1e-9 m) the law is a
// plain spring-damper k, b to (x₀, ẋ₀), so it is safe under the hold task.
//
// ControlOutput: stiffness is the diagonal of the world-frame stiffness matrix
// k (I − uuᵀ) + k_a uuᵀ in force this tick (k_a = k_bw behind the wall, 0
// between, k beyond), support_force the wall's push f_a·u (world; zero unless
// behind the wall), x_ref = in.x_ref.
//
// update() is noexcept and allocation-free; a non-finite force or torque (from
// a non-finite input the safety stage would refuse anyway) is replaced by zero
// and raises kFaultNaN. Divisions are guarded (l_m > 1e-9).

#include "backdrive/config/error.hpp"
#include "backdrive/controller.hpp"
#include "backdrive/controllers/controller_config.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/faults.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace backdrive::controllers {

/// Which part of the channel the hand is in.
enum class ChannelRegion : std::int8_t {
  kNoMove,      // no move presented: a spring-damper to the reference
  kBehindWall,  // x < x_wall: the wall pushes
  kBetween,     // x_wall <= x <= l_m: no axial force
  kBeyond,      // x > l_m: k holds the hand at the target
};

template <RobotModel M>
class BackWallChannel final : public Controller<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  using Base = Controller<kDof, kTask>;
  using typename Base::Input;
  using typename Base::Output;
  using VecX = Vector<kTask>;

  static constexpr double kMinMoveLength_m = 1e-9;  // a move shorter than this is no move
  static constexpr double kMaxStiffness = 1e5;      // N/m: the Params range (and the clamp of the task's k)
  static constexpr double kMaxDamping = 1e4;        // N·s/m

  struct Params {
    double aim_stiffness = 200.0;         // k [N/m]: 000 Fig. 5's range is ~155-215 N/m
    double back_wall_stiffness = 1000.0;  // k_bw [N/m]: constant (docs/controllers/channel.md, why 1000)
    double damping = 20.0;                // b [N·s/m]
    bool gravity_compensation = true;

    /// Throws ConfigError naming the file, the field and the allowed range.
    void validate(const std::string& file = kParamsInCode) const {
      detail::check_range(aim_stiffness, file, "controller.channel.aim_stiffness", 0.0, kMaxStiffness);
      detail::check_range(back_wall_stiffness, file, "controller.channel.back_wall_stiffness", 0.0, kMaxStiffness);
      detail::check_range(damping, file, "controller.channel.damping", 0.0, kMaxDamping);
    }
    static Params from_config(const ControllerConfig& cfg) {
      const config::YamlSection s = cfg.law("channel");
      s.allow_only({"aim_stiffness", "back_wall_stiffness", "damping", "gravity_compensation"});
      Params p;
      p.aim_stiffness = detail::read_number(s, "aim_stiffness", p.aim_stiffness);
      p.back_wall_stiffness = detail::read_number(s, "back_wall_stiffness", p.back_wall_stiffness);
      p.damping = detail::read_number(s, "damping", p.damping);
      p.gravity_compensation = s.boolean_or("gravity_compensation", p.gravity_compensation);
      p.validate(cfg.file);
      return p;
    }
  };

  /// The channel's force at one state, in parts (world frame).
  struct Forces {
    ChannelRegion region = ChannelRegion::kNoMove;
    VecX total = VecX::Zero();          // F [N]
    VecX axial = VecX::Zero();          // f_a·u [N] (no move: zero)
    VecX perpendicular = VecX::Zero();  // F_⊥ [N] (no move: zero)
    VecX axis = VecX::Zero();           // u (no move: zero)
    double aim_stiffness = 0.0;         // k in force [N/m]
    double axial_stiffness = 0.0;       // k_a in force [N/m]
    double x = 0.0, x_wall = 0.0, length = 0.0;  // axial position, wall, l_m [m]
    VecX stiffness_diagonal = VecX::Zero();       // diag(k (I − uuᵀ) + k_a uuᵀ) [N/m]
  };

  BackWallChannel(const M& model, const Params& params) : model_(model), params_(params) { params_.validate(); }

  void reset(const Input&) noexcept override {}

  /// The aim stiffness k this input asks for: the task's when finite and >= 0 (clamped), else the Params'.
  double aim_stiffness(const Input& in) const noexcept {
    const double k = in.move.aim_stiffness;
    if (std::isfinite(k) && k >= 0.0) return std::min(k, kMaxStiffness);
    return params_.aim_stiffness;
  }

  /// The channel's task-space force (000 eq. 9-10 in the slot frame). noexcept, no allocation.
  Forces forces(const Input& in) const noexcept {
    Forces f;
    const double k = aim_stiffness(in);
    const double b = params_.damping;
    f.aim_stiffness = k;
    const VecX& p = in.task.position;
    const VecX& v = in.task.velocity;
    const VecX d = in.move.to - in.move.from;
    const double l_m = d.norm();
    const bool active = in.move.active && in.move.from.allFinite() && std::isfinite(l_m) && l_m > kMinMoveLength_m;
    if (!active) {
      f.region = ChannelRegion::kNoMove;
      f.total = k * (in.x_ref - p) + b * (in.xd_ref - v);
      f.axial_stiffness = k;
      f.stiffness_diagonal = VecX::Constant(k);
      return f;
    }
    const VecX u = d / l_m;
    const VecX rel = p - in.move.from;
    const double x = rel.dot(u);
    const VecX e = rel - x * u;
    const double x_wall = std::min((in.x_ref - in.move.from).dot(u), l_m);
    const double xd_wall = in.xd_ref.dot(u);
    const double v_ax = v.dot(u);
    f.axis = u;
    f.x = x;
    f.x_wall = x_wall;
    f.length = l_m;
    f.perpendicular = -k * e - b * (v - v_ax * u);
    double f_ax = 0.0;
    if (x < x_wall) {
      f.region = ChannelRegion::kBehindWall;
      f_ax = params_.back_wall_stiffness * (x_wall - x) + b * (xd_wall - v_ax);
      f.axial_stiffness = params_.back_wall_stiffness;
    } else if (x <= l_m) {
      f.region = ChannelRegion::kBetween;
      f.axial_stiffness = 0.0;
    } else {
      f.region = ChannelRegion::kBeyond;
      f_ax = k * (l_m - x) - b * v_ax;
      f.axial_stiffness = k;
    }
    f.axial = f_ax * u;
    f.total = f.axial + f.perpendicular;
    f.stiffness_diagonal = VecX::Constant(k) + (f.axial_stiffness - k) * u.cwiseProduct(u);
    return f;
  }

  Output update(const Input& in) noexcept override {
    Output out;
    Forces f = forces(in);
    if (!f.total.allFinite()) {
      f.total.setZero();
      f.axial.setZero();
      out.fault_bits |= kFaultNaN;
    }
    out.tau_joint.noalias() = jacobian(model_, in.joint.position).transpose() * f.total;
    if (params_.gravity_compensation) out.tau_joint += gravity(model_, in.joint.position);
    if (!out.tau_joint.allFinite()) {
      out.tau_joint.setZero();
      out.fault_bits |= kFaultNaN;
    }
    out.x_ref = in.x_ref;
    out.stiffness = f.stiffness_diagonal.allFinite() ? f.stiffness_diagonal : VecX::Zero();
    if (f.region == ChannelRegion::kBehindWall) out.support_force = f.axial;
    return out;
  }

  const Params& params() const noexcept { return params_; }

 private:
  M model_;
  Params params_;
};

/// The law's entry in the factory's table (laws.hpp).
struct ChannelLaw {
  static constexpr const char* kName = "channel";
  // Assistive: it does work on the hand by design (the assistance), so the
  // passivity layer observes it but never damps it (factory.hpp, law_supplies_energy).
  static constexpr bool kSuppliesEnergy = true;
  static constexpr const char* kDescription =
      "back-wall minimum-jerk channel: k_bw behind the wall, no axial force between wall and target, k beyond it "
      "and across the axis (000 eq. 8-10)";
  template <RobotModel M>
  using Type = BackWallChannel<M>;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_CONTROLLERS_INSTANCES_CHANNEL(EXT, M) EXT template class BackWallChannel<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_CONTROLLERS_INSTANCES_CHANNEL, extern)

}  // namespace backdrive::controllers
