#pragma once
// The minimal-intervention controller of paper 002 (section 2.2.1, eq. 2-17):
// support only what the task needs, reaching the target in time, and let the
// patient choose the path.
//
// Position (any task dimension N = 1, 2, 3):
//   d_h = |p_t − p_h|                                    002 eq. (2)
//   ψ_z = (p_t − p_h)/d_h                                002 eq. (3)
//   ψ_x = p_h × ψ_z/|p_h × ψ_z|, ψ_y = ψ_z × ψ_x          002 eq. (4), Ψ = [ψ_x ψ_y ψ_z] eq. (5)
// Orientation (the 6-D form, a handle with rotational axes):
//   R_e = R_t R_hᵀ, ϑ_h its angle, φ_z its axis          002 eq. (6)-(8)
//   φ_x = (p_t − p_h) × φ_z/|…|, φ_y = φ_z × φ_x          002 eq. (9), Φ eq. (10), Υ = diag(Ψ, Φ) eq. (11)
// Distances and velocities in the local frames:
//   Υx = [0 0 d_h 0 0 ϑ_h]ᵀ,  Υẋ = Υᵀ [v_h; ω_h]          002 eq. (12)
// The z entry of Υẋ is the hand's speed toward the target (v_h·ψ_z), which is
// −ḋ_h: the "velocity" of a distance is an approach speed here. The reference
// distance (DistanceReference) follows the minimum-jerk law, 002 eq. (13) or
// the Hoff-Arbib feedback form eq. (14); its velocity is the same approach
// speed. 002 eq. (13) prints ẋ_r = x(t₀)(30τ⁴ − 60τ³ + 30τ²)/(t_f − t₀) ≥ 0,
// which is the wrong sign for the derivative of its own shrinking x_r but the
// right one as an approach speed, the convention of eq. (12) and of eq. (14)'s
// Q̇; the project reads it that way (docs/controllers/minimal_intervention.md).
//
// The support wrench in the local frames, 002 eq. (15), per distance axis
// (position along ψ_z, orientation about φ_z), with e = x − x_r (> 0: the hand
// is farther from the target than the reference):
//   along the axis:  e > 0:  K_x e + K_dz(e) (ẋ_r − ẋ)       (K_x e = −K_x(x_r − x))
//                    e ≤ 0:  K_da (ẋ_r − ẋ)
//   across it:       −K_d⊥ ẋ_⊥                                  (the viscous medium, always)
// and back to the world frame by 002 eq. (16), h = Υ Υh. Two readings, both in
// the docs: (a) 002's text says "the robot support is only active when the
// hand distance to the target is larger than the optimal distance"; by
// default K_da = 0 and the force along ψ_z is zero whenever the hand is ahead
// (issue 8). K_da = K_dz is eq. (15) as printed, damping relative to the
// reference on the axis too: for a robot with no hand on it, which nothing
// else damps once it is ahead (robots/manus_vertical.yaml). (b) K_dz(e) blends
// from K_da at e = 0 to K_dz over `fade` of e, so the force does not step when
// the hand falls behind the reference.
//
// Adaptive stiffness, 002 eq. (17), per tick of length Δt:
//   K(t_k) = (1 − η_p) K(t_{k−1}) + (e > ε ? K_0 |e| : 0),  K ∈ [0, K_max]
// with η_p = decay·Δt and K_0 = gain·Δt, so the parameters are rates and the
// law is the same at any loop rate (at 1 kHz, η_p = decay/1000).
//
// Degenerate cases 002 leaves open: eq. (3) at the target (d_h = 0) keeps the
// last well-defined axis (the force along it is K_x·d_h → 0 there anyway);
// eq. (4) when p_h is parallel to ψ_z (for instance at the origin) and eq. (9)
// when p_t − p_h is parallel to φ_z take any unit vector orthogonal to the
// axis (Eigen's unitOrthogonal): with equal damping on the two cross axes the
// wrench does not depend on that choice, only the reported frame does;
// eq. (7)-(8) are taken through the quaternion of R_e (Eigen::AngleAxis),
// well conditioned at ϑ = π where (8)'s 1/(2 sin ϑ) is not, and at ϑ = 0 the
// last well-defined axis is kept. A non-finite input gives a zero wrench and
// `finite = false`, never a NaN.
//
// Everything here is noexcept, fixed-size and allocation-free.

#include "backdrive/config/error.hpp"
#include "backdrive/controller.hpp"
#include "backdrive/controllers/controller_config.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/faults.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"
#include "backdrive/robots/rigid_handle.hpp"
#include "backdrive/trajectory/min_jerk.hpp"
#include "backdrive/types.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace backdrive::controllers::mic {

/// Which minimum-jerk law gives the reference distance.
enum class ReferenceForm {
  kFeedForward,  // 002 eq. (13): the closed-form quintic in τ = (t − t₀)/(t_f − t₀)
  kFeedback,     // 002 eq. (14): the Hoff-Arbib generator, stepped every tick
};

/// The reference distance to the target and its approach speed (−ḋ_r ≥ 0 on an unperturbed move).
struct Reference {
  double distance = 0.0;        // d_r or ϑ_r [m or rad]
  double approach_speed = 0.0;  // ẋ_r of 002 eq. (13)/(14) in the eq. (12) convention [m/s or rad/s]
};

/// One distance's minimum-jerk reference from d₀ at t₀ to 0 at t_f, 002 eq. (13) or (14).
class DistanceReference {
 public:
  explicit DistanceReference(ReferenceForm form = ReferenceForm::kFeedForward, double period_s = 0.001) noexcept
      : form_(form), generator_(period_s) {}

  /// Start from rest at distance d0 (>= 0) at t0, reaching zero at tf (> t0).
  void start(double d0, double t0_s, double tf_s) noexcept {
    d0_ = std::isfinite(d0) && d0 > 0.0 ? d0 : 0.0;
    t0_ = t0_s;
    tf_ = tf_s > t0_s ? tf_s : t0_s + 1e-3;
    Vector1 from = Vector1::Zero(), to = Vector1::Constant(d0_);  // Q: the distance covered (002 eq. 14)
    generator_.start(from, to, t0_, tf_);
    now_ = {d0_, 0.0};
  }

  /// The reference at loop time t_s (called once per tick, t non-decreasing).
  const Reference& advance(double t_s) noexcept {
    if (form_ == ReferenceForm::kFeedForward) {
      const double tau = (t_s - t0_) / (tf_ - t0_);  // 002 eq. (13), τ corrected (shared/papers/README.md)
      const MinJerkProfile p = min_jerk_profile(tau);
      now_.distance = d0_ * (1.0 - p.s);  // x(t₀)(1 − 10τ³ + 15τ⁴ − 6τ⁵)
      now_.approach_speed = tau > 0.0 && tau < 1.0 ? d0_ * p.ds / (tf_ - t0_) : 0.0;
    } else {
      // 002 eq. (14): the generator's first state is the distance covered, the second its rate.
      while (generator_.time() + 0.5 * generator_.period() <= t_s && !generator_.finished()) generator_.step();
      const MinJerkSample<1>& q = generator_.state();
      now_.distance = std::max(0.0, d0_ - q.position[0]);
      now_.approach_speed = generator_.finished() ? 0.0 : q.velocity[0];
    }
    return now_;
  }

  const Reference& reference() const noexcept { return now_; }
  double start_distance() const noexcept { return d0_; }
  double start_time() const noexcept { return t0_; }
  double end_time() const noexcept { return tf_; }
  ReferenceForm form() const noexcept { return form_; }

 private:
  ReferenceForm form_;
  HoffArbibGenerator<1> generator_;
  double d0_ = 0.0, t0_ = 0.0, tf_ = 1e-3;
  Reference now_{};
};

/// 002 eq. (17) with its parameters as rates (η_p = decay·Δt, K_0 = gain·Δt).
struct AdaptiveStiffnessParams {
  double initial = 100.0;  // K_x at the first move [N/m or N·m/rad]
  double gain = 0.0;       // K_0/Δt [N/m per m of lag per s]; 0: K_x stays at `initial`
  double decay = 0.0;      // η_p/Δt [1/s]; 0: no decay
  double epsilon = 0.0;    // ε [m or rad]: the lag below which K_x only decays
  double max = 1e4;        // upper bound of K_x
};

/// K_x after one tick of length dt_s with lag e = x − x_r, 002 eq. (17), clamped to [0, max].
inline double adapt_stiffness(double k_prev, double lag, double dt_s, const AdaptiveStiffnessParams& p) noexcept {
  if (!std::isfinite(k_prev)) k_prev = p.initial;
  if (!std::isfinite(lag) || !(dt_s > 0.0) || !std::isfinite(dt_s)) return std::clamp(k_prev, 0.0, p.max);
  const double eta = std::min(1.0, p.decay * dt_s);
  double k = (1.0 - eta) * k_prev;
  if (lag > p.epsilon) k += p.gain * dt_s * std::fabs(lag);  // K_0 |x_r − x|
  return std::clamp(k, 0.0, p.max);
}

/// Adaptive arm-weight support, 002 eq. (18)-(21), along the world's vertical
/// (up). The parameters are rates, as for eq. (17): k_g0 = gain·Δt, η_g = decay·Δt.
struct WeightSupportParams {
  bool enabled = false;
  double stiffness = 1000.0;  // k_pg [N/m], eq. (20)
  double damping = 50.0;      // k_vg [N·s/m], eq. (20)
  double gain = 10.0;         // k_g0/Δt [1/s], eq. (21)
  double decay = 0.2;         // η_g/Δt [1/s], eq. (21)
  double fade = 0.002;        // the height error over which eq. (20)'s damping blends in [m]
  double initial = 0.0;       // F_gff at the first move [N]
  double max = 40.0;          // bound of F_g and of F_gff [N]
};

/// One tick of the arm-weight support: F_g = F_gff + F_gfb (002 eq. 18), both up.
struct WeightSupport {
  double feedforward = 0.0;  // F_gff [N]
  double feedback = 0.0;     // F_gfb [N]
  double force() const noexcept { return feedforward + feedback; }
};

/// 002 eq. (19), its evident intent (the printed form is garbled): the reference
/// height moves from the start height h0 to the target height h_t in proportion
/// to the reference distance d_r over the start distance d0 (h_t when d0 = 0).
inline double reference_height(double h0, double h_t, double d_r, double d0) noexcept {
  if (!(d0 > 0.0) || !std::isfinite(d_r)) return h_t;
  return h_t + (h0 - h_t) * std::clamp(d_r / d0, 0.0, 1.0);
}

/// F_gfb of 002 eq. (20) for the height error e = p_rz − p_hz (> 0: the hand
/// is below its reference) and the hand's vertical speed: k_pg e − k_vg v_hz
/// while e > 0, else 0, with the damping blended in over `fade` of e so that
/// the force does not step when the hand drops below the reference (eq. 20 as
/// printed steps by k_vg v_hz there).
inline double weight_feedback(double height_error, double v_up, const WeightSupportParams& p) noexcept {
  if (!(height_error > 0.0) || !std::isfinite(v_up)) return 0.0;
  const double w = p.fade > 0.0 ? std::min(1.0, height_error / p.fade) : 1.0;
  return p.stiffness * height_error - w * p.damping * v_up;
}

/// One tick of 002 eq. (18)-(21). With a reference (`have_reference`), F_gfb of
/// eq. (20) and eq. (21)'s update F_gff = (1 − η_g) F_gff + k_g0 F_gfb; without
/// one (free mode) F_gfb = 0 and F_gff holds: eq. (21) adapts on the patient's
/// performance, which only a reference measures (docs/controllers/minimal_intervention.md).
/// F_gff stays in [0, max] (the support never pulls the arm down) and F_g ≤ max.
inline WeightSupport step_weight_support(const WeightSupport& prev, bool have_reference, double height_error,
                                         double v_up, double dt_s, const WeightSupportParams& p) noexcept {
  WeightSupport w;
  const double max = std::max(0.0, p.max);
  w.feedforward = std::isfinite(prev.feedforward) ? std::clamp(prev.feedforward, 0.0, max) : p.initial;
  if (!have_reference || !(dt_s > 0.0) || !std::isfinite(dt_s)) return w;
  w.feedback = weight_feedback(height_error, v_up, p);                         // 002 eq. (20)
  const double eta = std::min(1.0, p.decay * dt_s);
  w.feedforward = (1.0 - eta) * w.feedforward + p.gain * dt_s * w.feedback;  // 002 eq. (21)
  w.feedforward = std::clamp(w.feedforward, 0.0, max);
  w.feedback = std::clamp(w.feedback, -w.feedforward, max - w.feedforward);  // 0 ≤ F_g ≤ max (eq. 18)
  return w;
}

/// The split of the support between elbow and wrist of an exoskeleton, 002
/// eq. (22)-(23): F_ge = λ_e F_g, F_gw = λ_w F_g with λ_e + λ_w = 1 (002:
/// λ_e ≈ 0.7 from anthropometric data). An end-effector robot applies the
/// whole F_g at the handle (λ_w = 1).
struct WeightSplit {
  double elbow = 0.0, wrist = 0.0;  // [N]
};
inline WeightSplit split_weight_support(double f_g, double lambda_elbow = 0.7) noexcept {
  const double le = std::isfinite(lambda_elbow) ? std::clamp(lambda_elbow, 0.0, 1.0) : 0.7;
  return {le * f_g, (1.0 - le) * f_g};
}

/// Redundancy control of an exoskeleton's arm, 002 eq. (24): a soft impedance on
/// the angle β between the elbow joint axis and the horizontal plane, toward
/// β_ref ≈ π/3, acting on the swivel of the elbow about the shoulder-wrist axis.
struct RedundancyParams {
  double stiffness = 2.0;               // k_red [N·m/rad] ("very soft")
  double damping = 0.2;                 // [N·m·s/rad] on β̇
  // β_ref [rad], signed like β = asin(n_z): π/3 for one arm side, −π/3 for the
  // other (n = a × u flips with the arm's side)
  double reference = 1.0471975511965976;
  double min_radius = 0.05;             // below this swivel radius the torque fades as (ρ/ρ_min)² [m]
  double max_force_N = 20.0;            // the bound of |F_red| [N]
};

/// The force pair of 002 eq. (24) and the geometry behind it.
struct RedundancyForce {
  Vector3 elbow = Vector3::Zero();  // F_red at the elbow, along the elbow joint axis (the swivel tangent) [N]
  Vector3 wrist = Vector3::Zero();  // −F_red at the wrist [N]
  double torque = 0.0;              // τ_red about the shoulder-wrist axis [N·m]
  double radius = 0.0;              // ρ, the swivel arc's radius [m]
  double angle = 0.0;               // β = asin(n_z), the elbow axis's signed angle to the horizontal plane [rad]
  bool valid = false;               // false: arm straight (ρ ≈ 0) or shoulder at the wrist: no force
};

/// 002 eq. (24) from the shoulder, elbow and wrist positions (world, z up) and
/// the elbow's and wrist's velocities. With a the unit shoulder-wrist axis,
/// c the elbow's foot on it, ρ = |e − c| and u = (e − c)/ρ, the swivel tangent
/// n = a × u is the elbow joint axis (normal to the arm's plane). Rotating the
/// elbow by dφ about a turns n by −u dφ, so with the signed β = asin(n_z)
/// (smooth through a horizontal elbow axis): dβ/dφ = −u_z/√(u_z² + a_z²)
/// (= −u_z/cos β, bounded). The impedance τ_red = −(k (β − β_ref) + b β̇) dβ/dφ
/// with β̇ = dβ/dφ·φ̇ and φ̇ = (v_e − λ v_w)·n/ρ, λ = |c − s|/|w − s| (the
/// shoulder at rest), faded by (ρ/ρ_min)² below ρ_min (F = τ/ρ would grow
/// without bound as the arm straightens); the force F = τ_red/ρ along n at
/// the elbow, |F| ≤ max_force_N, and −F at the wrist (zero net force; the
/// torque about a is τ_red).
inline RedundancyForce redundancy_force(const Vector3& shoulder, const Vector3& elbow, const Vector3& wrist,
                                        const Vector3& elbow_velocity, const Vector3& wrist_velocity,
                                        const RedundancyParams& p) noexcept {
  RedundancyForce r;
  if (!shoulder.allFinite() || !elbow.allFinite() || !wrist.allFinite()) return r;
  const Vector3 sw = wrist - shoulder;
  const double length = sw.norm();
  if (!(length > 1e-6)) return r;
  const Vector3 a = sw / length;
  const double along = (elbow - shoulder).dot(a);
  const Vector3 radial = elbow - shoulder - along * a;
  r.radius = radial.norm();
  if (!(r.radius > 1e-6)) return r;
  const Vector3 u = radial / r.radius;
  const Vector3 n = a.cross(u);
  r.angle = std::asin(std::clamp(n.z(), -1.0, 1.0));
  const double cz = std::sqrt(u.z() * u.z() + a.z() * a.z());
  const double dbeta = cz > 1e-12 ? -u.z() / cz : 0.0;
  double swivel_rate = 0.0;
  if (elbow_velocity.allFinite() && wrist_velocity.allFinite()) {
    swivel_rate = (elbow_velocity - (along / length) * wrist_velocity).dot(n) / r.radius;
  }
  r.torque = -(p.stiffness * (r.angle - p.reference) + p.damping * dbeta * swivel_rate) * dbeta;
  if (p.min_radius > 0.0 && r.radius < p.min_radius) {
    const double f = r.radius / p.min_radius;
    r.torque *= f * f;
  }
  const double limit = std::max(0.0, p.max_force_N) * r.radius;  // |F| = |τ|/ρ ≤ max_force_N
  r.torque = std::clamp(r.torque, -limit, limit);
  r.elbow = (r.torque / r.radius) * n;  // 002 eq. (24)
  r.wrist = -r.elbow;
  r.valid = std::isfinite(r.torque) && r.elbow.allFinite();
  if (!r.valid) r = RedundancyForce{};
  return r;
}

/// The constrained mode's force (002 §3.2: "an impedance controller is used to
/// constrain the movement of the hand to the grid").
template <int N>
struct ConstraintForce {
  Vector<N> force = Vector<N>::Zero();    // [N, world]
  Vector<N> closest = Vector<N>::Zero();  // the nearest point of the path or grid [m]
  Vector<N> stiffness = Vector<N>::Zero();  // the diagonal of the constraint's stiffness [N/m]
};

/// Held on the segment from → to: F = −k (p − c) − b (v − (v·u)u), c the
/// segment's nearest point (u its direction); past an end the spring pulls the
/// hand back to that end. A segment of zero length is a point.
template <int N>
ConstraintForce<N> path_constraint(const Vector<N>& p, const Vector<N>& v, const Vector<N>& from, const Vector<N>& to,
                                   double k, double b) noexcept {
  ConstraintForce<N> c;
  const Vector<N> seg = to - from;
  const double length = seg.norm();
  Vector<N> u = Vector<N>::Zero();
  double s = 0.0;
  if (length > 1e-12) {
    u = seg / length;
    s = std::clamp((p - from).dot(u), 0.0, length);
  }
  c.closest = from + s * u;
  const Vector<N> across_v = v - v.dot(u) * u;
  c.force = -k * (p - c.closest) - b * across_v;
  c.stiffness = k * (Vector<N>::Ones() - u.cwiseProduct(u));
  return c;
}

/// Held on a square grid in the plane (lines x = x₀ + i·h and y = y₀ + j·h
/// through `origin`): the potential ½k·dx²dy²/(dx² + dy²), dx and dy the
/// distances to the nearest line of each family, a smooth nearest-line spring
/// (−k dx near a line x = const, zero along every line, no step where the
/// nearest line changes; only at a cell's centre, an unstable point, does
/// it turn), and damping across the line with the same weights.
inline ConstraintForce<2> grid_constraint(const Vector2& p, const Vector2& v, const Vector2& origin, double h,
                                          double k, double b) noexcept {
  ConstraintForce<2> c;
  c.closest = p;
  if (!(h > 0.0)) return c;
  const Vector2 r = p - origin;
  const double dx = r.x() - h * std::round(r.x() / h), dy = r.y() - h * std::round(r.y() / h);
  const double a = dx * dx, bb = dy * dy, sum = a + bb;
  if (!(sum > 0.0)) return c;  // on an intersection
  const double wx = bb * bb / (sum * sum), wy = a * a / (sum * sum);
  c.force = Vector2(-k * dx * wx - b * wx * v.x(), -k * dy * wy - b * wy * v.y());
  c.closest = a <= bb ? Vector2(p.x() - dx, p.y()) : Vector2(p.x(), p.y() - dy);
  c.stiffness = Vector2(k * wx, k * wy);
  return c;
}

/// Damping of one distance channel (position: N·s/m, orientation: N·m·s/rad).
struct AxisDamping {
  double along = 10.0;   // K_dz: along ψ_z (φ_z) behind the reference
  double across = 10.0;  // K_d⊥: the viscous medium across the axis, always
  double fade = 0.002;   // the lag over which the axial damping blends between its two values [m or rad]
  double ahead = 0.0;    // K_dz while ahead: 0, nothing along the axis (issue 8); = along: 002 eq. (15) as printed
};

/// The axial part of 002 eq. (15) for lag e, approach speeds of reference and hand, stiffness k.
inline double axial_support(double lag, double approach_ref, double approach_hand, double k,
                            const AxisDamping& b) noexcept {
  const double relative = approach_ref - approach_hand;
  if (!(lag > 0.0)) return b.ahead * relative;  // ahead of (or at) the reference: no spring
  const double w = b.fade > 0.0 ? std::min(1.0, lag / b.fade) : 1.0;
  return k * lag + (b.ahead + w * (b.along - b.ahead)) * relative;
}

/// A unit vector orthogonal to `a` (unit), chosen as 002 eq. (4)/(9) choose it from
/// `b × a` when that is well defined, else any (Eigen's unitOrthogonal).
inline Vector3 cross_axis(const Vector3& b, const Vector3& a) noexcept {
  const Vector3 c = b.cross(a);
  const double n = c.norm();
  if (n > 1e-9 * std::max(1.0, b.norm())) return c / n;
  return a.unitOrthogonal();
}

/// The local frame Ψ (002 eq. 4-5) with columns [ψ_x ψ_y ψ_z] for a 3-D position; in
/// 2-D the columns are [ψ_⊥ ψ_z] with ψ_⊥ = ψ_z turned by −90° (right-handed; ψ_y of
/// eq. 4 for a hand in the plane, up to sign); in 1-D, [ψ_z].
template <int N>
Matrix<N> psi_frame(const Vector<N>& p_hand, const Vector<N>& psi_z) noexcept {
  Matrix<N> f;
  if constexpr (N == 1) {
    f(0, 0) = psi_z[0];
  } else if constexpr (N == 2) {
    f.col(0) = Vector2(psi_z[1], -psi_z[0]);  // right-handed: det [ψ_⊥ ψ_z] = +1
    f.col(1) = psi_z;
  } else {
    static_assert(N == 3, "positions are 1-, 2- or 3-dimensional");
    const Vector3 x = cross_axis(p_hand, psi_z);  // 002 eq. (4)
    f.col(0) = x;
    f.col(1) = psi_z.cross(x);
    f.col(2) = psi_z;
  }
  return f;
}

/// The position part of the support (002 eq. 2-5, 12, 15, 16) at one instant.
template <int N>
struct PositionSupport {
  Vector<N> force = Vector<N>::Zero();   // h's force part, world [N]
  Vector<N> axis = Vector<N>::Zero();    // ψ_z used (unit; the last well-defined at the target)
  Matrix<N> frame = Matrix<N>::Identity();  // Ψ (columns: the cross axes, then ψ_z)
  double distance = 0.0;                 // d_h [m]
  double lag = 0.0;                      // e = d_h − d_r [m]
  double axial_force = 0.0;              // the ψ_z component of `force` [N]
  bool behind = false;                   // e > 0: the spring acts
  bool finite = true;                    // false: a non-finite input; force is zero
};

/// Distances below this have no direction of their own (002 eq. 3 is 0/0).
inline constexpr double kMinDirectionDistance = 1e-9;

/// ψ_z toward the target (002 eq. 3), or the fallback (normalised; the last coordinate
/// axis when it is unusable) where the hand is at the target.
template <int N>
Vector<N> direction_to(const Vector<N>& p_hand, const Vector<N>& p_target, const Vector<N>& fallback_axis) noexcept {
  const Vector<N> r = p_target - p_hand;
  const double d = r.norm();
  if (d > kMinDirectionDistance) return r / d;
  const double n = fallback_axis.allFinite() ? fallback_axis.norm() : 0.0;
  return n > 0.0 ? Vector<N>(fallback_axis / n) : Vector<N>::Unit(N - 1);
}

template <int N>
PositionSupport<N> position_support(const Vector<N>& p_hand, const Vector<N>& v_hand, const Vector<N>& p_target,
                                    const Reference& ref, double stiffness, const AxisDamping& b,
                                    const Vector<N>& fallback_axis) noexcept {
  PositionSupport<N> s;
  if (!p_hand.allFinite() || !v_hand.allFinite() || !p_target.allFinite() || !std::isfinite(ref.distance) ||
      !std::isfinite(ref.approach_speed) || !std::isfinite(stiffness)) {
    s.finite = false;
    return s;
  }
  s.distance = (p_target - p_hand).norm();                 // 002 eq. (2)
  s.axis = direction_to<N>(p_hand, p_target, fallback_axis);  // 002 eq. (3)
  s.frame = psi_frame<N>(p_hand, s.axis);
  // 002 eq. (12): the velocity in the local frame; (15) there; (16) back.
  const Vector<N> v_local = s.frame.transpose() * v_hand;
  Vector<N> h_local = -b.across * v_local;  // the cross axes: the viscous medium
  s.lag = s.distance - ref.distance;
  s.behind = s.lag > 0.0;
  s.axial_force = axial_support(s.lag, ref.approach_speed, v_local[N - 1], stiffness, b);
  h_local[N - 1] = s.axial_force;
  s.force = s.frame * h_local;
  return s;
}

/// The orientation part (002 eq. 6-12, 15, 16): a torque about φ_z and damping across it.
struct OrientationSupport {
  Vector3 torque = Vector3::Zero();     // h's torque part, world [N·m]
  Vector3 axis = Vector3::UnitZ();      // φ_z used (unit)
  Matrix3 frame = Matrix3::Identity();  // Φ = [φ_x φ_y φ_z]
  double angle = 0.0;                   // ϑ_h [rad], in [0, π]
  double lag = 0.0;                     // ϑ_h − ϑ_r [rad]
  double axial_torque = 0.0;            // the φ_z component of `torque` [N·m]
  bool behind = false;
  bool finite = true;
};

/// Angles below this have no axis of their own (002 eq. 8 is 0/0).
inline constexpr double kMinDirectionAngle = 1e-9;

/// The rotation that takes the hand's orientation to the target's, R_e = R_t R_hᵀ
/// (002 eq. 6), as its angle ϑ ∈ [0, π] and unit axis (eq. 7-8), through the unit
/// quaternion of R_e (well conditioned at ϑ = π, where eq. 8's 1/(2 sin ϑ) is
/// not). `has_axis` is false below kMinDirectionAngle (the axis is then noise).
struct RelativeRotation {
  double angle = 0.0;
  Vector3 axis = Vector3::UnitZ();
  bool has_axis = false;
  bool half_turn = false;  // ϑ = π to rounding: the axis's sign is arbitrary
};
inline RelativeRotation relative_rotation(const Matrix3& r_hand, const Matrix3& r_target) noexcept {
  RelativeRotation e;
  Eigen::Quaterniond q(Matrix3(r_target * r_hand.transpose()));  // 002 eq. (6)
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // the shorter way round: ϑ ≤ π
  const double sin_half = q.vec().norm();
  e.angle = 2.0 * std::atan2(sin_half, q.w());
  e.has_axis = e.angle > kMinDirectionAngle && sin_half > 0.0;
  if (e.has_axis) e.axis = q.vec() / sin_half;
  e.half_turn = std::fabs(q.w()) < 1e-12;
  return e;
}

inline OrientationSupport orientation_support(const Matrix3& r_hand, const Vector3& w_hand, const Matrix3& r_target,
                                              const Vector3& p_hand, const Vector3& p_target, const Reference& ref,
                                              double stiffness, const AxisDamping& b,
                                              const Vector3& fallback_axis) noexcept {
  OrientationSupport s;
  if (!r_hand.allFinite() || !w_hand.allFinite() || !r_target.allFinite() || !p_hand.allFinite() ||
      !p_target.allFinite() || !std::isfinite(ref.distance) || !std::isfinite(ref.approach_speed) ||
      !std::isfinite(stiffness)) {
    s.finite = false;
    return s;
  }
  // 002 eq. (6)-(8): R_e = R_t R_hᵀ, a turn about φ_z by ϑ_h ∈ [0, π].
  const RelativeRotation e = relative_rotation(r_hand, r_target);
  s.angle = e.angle;
  if (e.has_axis) {
    s.axis = e.axis;
    // At ϑ = π the turn about −φ_z is the same turn, and q.w's sign is noise: keep the
    // axis the previous tick used (the fallback) so the torque does not flip.
    if (e.half_turn && fallback_axis.allFinite() && s.axis.dot(fallback_axis) < 0.0) s.axis = -s.axis;
  } else {
    const double n = fallback_axis.allFinite() ? fallback_axis.norm() : 0.0;
    s.axis = n > 0.0 ? Vector3(fallback_axis / n) : Vector3::UnitZ();
  }
  const Vector3 x = cross_axis(p_target - p_hand, s.axis);  // 002 eq. (9)
  s.frame.col(0) = x;
  s.frame.col(1) = s.axis.cross(x);
  s.frame.col(2) = s.axis;
  const Vector3 w_local = s.frame.transpose() * w_hand;  // 002 eq. (12)
  Vector3 h_local = -b.across * w_local;
  s.lag = s.angle - ref.distance;
  s.behind = s.lag > 0.0;
  s.axial_torque = axial_support(s.lag, ref.approach_speed, w_local[2], stiffness, b);
  h_local[2] = s.axial_torque;
  s.torque = s.frame * h_local;  // 002 eq. (16)
  return s;
}

/// Scales v down to norm at most `limit` (direction kept); a non-finite v becomes zero.
template <int N>
Vector<N> limit_norm(const Vector<N>& v, double limit) noexcept {
  if (!v.allFinite()) return Vector<N>::Zero();
  const double n = v.norm();
  return n > limit && n > 0.0 ? Vector<N>(v * (limit / n)) : v;
}

}  // namespace backdrive::controllers::mic

namespace backdrive::controllers {

/// The minimal-intervention law on a robot, 002 eq. (2)-(5), (12)-(17), for a
/// position task of the model's dimension (1-3), or a full pose (a 6-D task,
/// kPose: the position channel on x's first three coordinates and the
/// orientation channel of eq. (6)-(12) on its rotation vector, each with its
/// own reference, eq. (17) stiffness and bound; docs/controllers/
/// minimal_intervention.md, "The full pose"). Modes (002 section 3.2): while the
/// task presents a move (ControlInput::move, target `to`), reaching: the
/// reference distance starts at the hand's distance when the move appears and
/// reaches zero move_time_s later (the task's t_m; Params::move_time_s when the
/// task gives none); a move marked `constrained`: held on the path from → to
/// (or, Params::grid_spacing > 0 in 2-D, on a square grid through `from`) by
/// an impedance across it, the viscous medium along it (002 §3.2's third mode);
/// a move marked `moving_target` (002 Fig. 11): the target moves along the
/// task's path (`to` each tick), the reference sphere of radius d_r (the task's
/// lead_distance_m, Params::lead_distance_m when it gives none; a change of it
/// followed by eq. (14)'s generator over lead_time_s) travels with it, and eq. (12)-(17) act on the hand's distance
/// and velocity relative to the target (its velocity the difference of `to`,
/// d_r's rate the difference of the lead; the medium across ψ_z damps the
/// velocity relative to the target too, so it carries the hand along with it;
/// a `to` that moves faster than kMaxTargetSpeed is a new target, blended);
/// without a move, free: the viscous medium only (−K_d⊥ v). A
/// change of mode, target or path never steps the force: the difference between the
/// last force and the new one decays linearly over Params::switch_blend_s.
/// The adaptive stiffness K_x carries over from move to move (frozen between
/// moves); eq. (17) steps before eq. (15) in each tick, so the force at t_k uses
/// K_x(t_k). The reference starts when the move is presented (MoveGuidance has
/// no start time). |F| is limited to max_force_N, then scaled down (its
/// direction kept) until no joint of τ = Jᵀ F (+ g) exceeds its peak torque.
///
/// ControlOutput: x_ref is the point of the reference sphere (radius d_r about
/// the target) on the line to the hand, p_t − d_r ψ_z (002 Fig. 2); stiffness
/// the diagonal of K_x ψ_z ψ_zᵀ, eq. (17)'s stiffness whether or not the spring
/// acts this tick (002 Fig. 8 shows it as a bar); support_force the support as
/// applied (world): the axial support f_z ψ_z plus, with weight_support, the
/// arm-weight support F_g of eq. (18) along the vertical.
///
/// Arm-weight support (Params::weight, 002 eq. 18-21; a task with a vertical
/// axis: 3-D, or the 1-D vertical module): F_g = F_gff + F_gfb up at the
/// handle in every mode. While reaching, the reference height of eq. (19)
/// moves from the hand's height at t₀ to the target's with d_r/d₀, F_gfb of
/// eq. (20) acts while the hand is below it, and eq. (21) adapts F_gff; in free
/// mode F_gfb = 0 and F_gff holds.
///
/// Behind the reference the axial damping is at least 2ζ√(K_x m_ψ) (m_ψ the
/// robot's inertia along ψ_z, Params::damping_ratio ζ): without it the adapted
/// spring throws a hand with little damping of its own (a bare robot) past the
/// reference, where nothing along the axis stops it.
template <RobotModel M>
class MinimalIntervention final : public Controller<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  using Base = Controller<kDof, kTask>;
  using typename Base::Input;
  using typename Base::Output;
  using VecX = Vector<kTask>;
  /// A full-pose task (6-D: x = [p; r], p the position, r the rotation vector of
  /// the orientation; the task velocity the twist [v; ω], the force the wrench
  /// [F; τ]): position and orientation each have their distance, reference and
  /// support (002 eq. 2-12, 15-16, Υ = diag(Ψ, Φ) eq. 11).
  static constexpr bool kPose = kTask == 6;
  static_assert(kTask <= 3 || kPose, "mic's task is a 1-, 2- or 3-D position or a 6-D pose");
  static constexpr int kPos = kPose ? 3 : kTask;  // the position coordinates: x's first kPos
  using VecP = Vector<kPos>;

  static constexpr double kMaxStiffness = 1e5;  // N/m: the Params range
  static constexpr double kMaxDamping = 1e4;    // N·s/m
  /// A moving target faster than this between two ticks jumped (002 Fig. 11's target travels) [m/s].
  static constexpr double kMaxTargetSpeed = 5.0;
  /// The task axis that points up (world z): the last of a 3-D or 1-D (vertical) task; none in a planar one.
  static constexpr int kVertical = kTask == 2 ? -1 : (kPose ? 2 : kTask - 1);

  struct Params {
    mic::ReferenceForm reference = mic::ReferenceForm::kFeedForward;
    mic::AxisDamping damping{};            // K_dz along ψ_z (behind only), K_d⊥ across, the fade
    mic::AdaptiveStiffnessParams stiffness{100.0, 5000.0, 0.5, 0.005, 1000.0};
    double move_time_s = 1.5;              // t_f − t₀ when the task gives none [s]
    double max_force_N = 40.0;             // |F| bound before the safety stage's own
    double switch_blend_s = 0.05;          // mode and target switches: the force difference decays over this
    // ζ: behind the reference the axial damping is at least 2ζ√(K_x m_ψ), m_ψ = ψ_zᵀ Λ(q) ψ_z the
    // robot's inertia along the axis, so that the adapted spring does not throw the hand past the
    // reference (0: damping_along only)
    double damping_ratio = 1.0;
    bool gravity_compensation = true;
    mic::WeightSupportParams weight{};     // 002 eq. (18)-(21), off unless weight_support: true
    double constraint_stiffness = 500.0;   // the constrained mode's spring across the path [N/m]
    double constraint_damping = 20.0;      // and its damper across it [N·s/m]
    double grid_spacing = 0.0;             // > 0: constrained to a square grid of this spacing (2-D) [m]
    double lead_distance_m = 0.02;         // a moving target's d_r when the task gives none (002 Fig. 11) [m]
    double lead_time_s = 0.3;              // d_r follows a change of the task's lead over this (eq. 14) [s]
    // The orientation channel of a 6-D (pose) task: eq. (15)'s damping about φ_z and
    // across it [N·m·s/rad; fade in rad], eq. (17)'s stiffness [N·m/rad; ε in rad],
    // the bound of |τ| [N·m]. Ignored (and refused in a robot file) for a position task.
    mic::AxisDamping orientation_damping{0.1, 0.1, 0.02, 0.0};
    mic::AdaptiveStiffnessParams orientation_stiffness{1.0, 50.0, 0.5, 0.02, 10.0};
    double max_torque_Nm = 3.0;

    void validate(const std::string& file = kParamsInCode) const {
      detail::check_range(damping.along, file, "controller.mic.damping_along", 0.0, kMaxDamping);
      detail::check_range(damping.across, file, "controller.mic.damping_across", 0.0, kMaxDamping);
      detail::check_range(damping.fade, file, "controller.mic.damping_fade_m", 0.0, 1.0);
      detail::check_range(damping.ahead, file, "controller.mic.damping_ahead", 0.0, kMaxDamping);
      detail::check_range(stiffness.max, file, "controller.mic.stiffness_max", 0.0, kMaxStiffness);
      detail::check_range(stiffness.initial, file, "controller.mic.stiffness_initial", 0.0, stiffness.max);
      detail::check_range(stiffness.gain, file, "controller.mic.stiffness_gain", 0.0, 1e9);
      detail::check_range(stiffness.decay, file, "controller.mic.stiffness_decay", 0.0, 1e3);
      detail::check_range(stiffness.epsilon, file, "controller.mic.stiffness_epsilon_m", 0.0, 1.0);
      detail::check_range(move_time_s, file, "controller.mic.move_time_s", 0.05, 60.0);
      detail::check_range(max_force_N, file, "controller.mic.max_force_N", 0.0, 1e4);
      detail::check_range(switch_blend_s, file, "controller.mic.switch_blend_s", 0.0, 5.0);
      detail::check_range(damping_ratio, file, "controller.mic.damping_ratio", 0.0, 10.0);
      detail::check_range(weight.stiffness, file, "controller.mic.weight_stiffness", 0.0, kMaxStiffness);
      detail::check_range(weight.damping, file, "controller.mic.weight_damping", 0.0, kMaxDamping);
      detail::check_range(weight.gain, file, "controller.mic.weight_gain", 0.0, 1e4);
      detail::check_range(weight.decay, file, "controller.mic.weight_decay", 0.0, 1e3);
      detail::check_range(weight.fade, file, "controller.mic.weight_fade_m", 0.0, 1.0);
      detail::check_range(weight.max, file, "controller.mic.weight_max_N", 0.0, 1e3);
      detail::check_range(weight.initial, file, "controller.mic.weight_initial_N", 0.0, weight.max);
      detail::check_range(constraint_stiffness, file, "controller.mic.constraint_stiffness", 0.0, kMaxStiffness);
      detail::check_range(constraint_damping, file, "controller.mic.constraint_damping", 0.0, kMaxDamping);
      detail::check_range(grid_spacing, file, "controller.mic.grid_spacing_m", 0.0, 10.0);
      detail::check_range(lead_distance_m, file, "controller.mic.lead_distance_m", 0.0, 10.0);
      detail::check_range(lead_time_s, file, "controller.mic.lead_time_s", 0.01, 60.0);
      detail::check_range(orientation_damping.along, file, "controller.mic.orientation_damping_along", 0.0, kMaxDamping);
      detail::check_range(orientation_damping.across, file, "controller.mic.orientation_damping_across", 0.0,
                          kMaxDamping);
      detail::check_range(orientation_damping.fade, file, "controller.mic.orientation_damping_fade_rad", 0.0, 3.2);
      detail::check_range(orientation_damping.ahead, file, "controller.mic.orientation_damping_ahead", 0.0, kMaxDamping);
      detail::check_range(orientation_stiffness.max, file, "controller.mic.orientation_stiffness_max", 0.0,
                          kMaxStiffness);
      detail::check_range(orientation_stiffness.initial, file, "controller.mic.orientation_stiffness_initial", 0.0,
                          orientation_stiffness.max);
      detail::check_range(orientation_stiffness.gain, file, "controller.mic.orientation_stiffness_gain", 0.0, 1e9);
      detail::check_range(orientation_stiffness.decay, file, "controller.mic.orientation_stiffness_decay", 0.0, 1e3);
      detail::check_range(orientation_stiffness.epsilon, file, "controller.mic.orientation_stiffness_epsilon_rad", 0.0,
                          3.2);
      detail::check_range(max_torque_Nm, file, "controller.mic.max_torque_Nm", 0.0, 1e3);
      if (grid_spacing > 0.0 && kTask != 2) {
        throw ConfigError(file, "controller.mic.grid_spacing_m",
                          "the grid is a square grid in the plane: only for a 2-D task (set 0, the path from -> to)");
      }
      if (weight.enabled && kVertical < 0) {
        throw ConfigError(file, "controller.mic.weight_support",
                          "a planar robot's handle moves in a horizontal plane: its task has no vertical axis for "
                          "the arm-weight support (002 eq. 18-21); set weight_support: false");
      }
    }
    static Params from_config(const ControllerConfig& cfg) {
      const config::YamlSection s = cfg.law("mic");
      s.allow_only({"reference", "damping_along", "damping_across", "damping_fade_m", "damping_ahead", "stiffness_initial",
                    "stiffness_gain", "stiffness_decay", "stiffness_epsilon_m", "stiffness_max", "move_time_s",
                    "max_force_N", "switch_blend_s", "damping_ratio", "gravity_compensation", "weight_support",
                    "weight_stiffness", "weight_damping", "weight_gain", "weight_decay", "weight_fade_m",
                    "weight_initial_N", "weight_max_N", "constraint_stiffness", "constraint_damping",
                    "grid_spacing_m", "lead_distance_m", "lead_time_s", "orientation_damping_along",
                    "orientation_damping_across", "orientation_damping_fade_rad", "orientation_damping_ahead",
                    "orientation_stiffness_initial", "orientation_stiffness_gain", "orientation_stiffness_decay",
                    "orientation_stiffness_epsilon_rad", "orientation_stiffness_max", "max_torque_Nm"});
      if constexpr (!kPose) {
        for (const char* key : {"orientation_damping_along", "orientation_damping_across", "orientation_damping_fade_rad",
                                "orientation_damping_ahead", "orientation_stiffness_initial",
                                "orientation_stiffness_gain", "orientation_stiffness_decay",
                                "orientation_stiffness_epsilon_rad", "orientation_stiffness_max", "max_torque_Nm"}) {
          if (s.has(key)) {
            throw ConfigError(cfg.file, s.element(key),
                              "the orientation channel is for a full-pose (6-D) task; this robot's task is " +
                                  std::to_string(kTask) + "-D position");
          }
        }
      }
      Params p;
      const std::string form = s.word_or("reference", "feedforward");
      if (form == "feedforward") {
        p.reference = mic::ReferenceForm::kFeedForward;
      } else if (form == "feedback") {
        p.reference = mic::ReferenceForm::kFeedback;
      } else {
        throw ConfigError(cfg.file, s.element("reference"),
                          "'" + form + "' is not a reference form (feedforward: 002 eq. 13, feedback: eq. 14)");
      }
      p.damping.along = detail::read_number(s, "damping_along", p.damping.along);
      p.damping.across = detail::read_number(s, "damping_across", p.damping.across);
      p.damping.fade = detail::read_number(s, "damping_fade_m", p.damping.fade);
      p.damping.ahead = detail::read_number(s, "damping_ahead", p.damping.ahead);
      p.stiffness.initial = detail::read_number(s, "stiffness_initial", p.stiffness.initial);
      p.stiffness.gain = detail::read_number(s, "stiffness_gain", p.stiffness.gain);
      p.stiffness.decay = detail::read_number(s, "stiffness_decay", p.stiffness.decay);
      p.stiffness.epsilon = detail::read_number(s, "stiffness_epsilon_m", p.stiffness.epsilon);
      p.stiffness.max = detail::read_number(s, "stiffness_max", p.stiffness.max);
      p.move_time_s = detail::read_number(s, "move_time_s", p.move_time_s);
      p.max_force_N = detail::read_number(s, "max_force_N", p.max_force_N);
      p.switch_blend_s = detail::read_number(s, "switch_blend_s", p.switch_blend_s);
      p.damping_ratio = detail::read_number(s, "damping_ratio", p.damping_ratio);
      p.gravity_compensation = s.boolean_or("gravity_compensation", p.gravity_compensation);
      p.weight.enabled = s.boolean_or("weight_support", p.weight.enabled);
      p.weight.stiffness = detail::read_number(s, "weight_stiffness", p.weight.stiffness);
      p.weight.damping = detail::read_number(s, "weight_damping", p.weight.damping);
      p.weight.gain = detail::read_number(s, "weight_gain", p.weight.gain);
      p.weight.decay = detail::read_number(s, "weight_decay", p.weight.decay);
      p.weight.fade = detail::read_number(s, "weight_fade_m", p.weight.fade);
      p.weight.initial = detail::read_number(s, "weight_initial_N", p.weight.initial);
      p.weight.max = detail::read_number(s, "weight_max_N", p.weight.max);
      p.constraint_stiffness = detail::read_number(s, "constraint_stiffness", p.constraint_stiffness);
      p.constraint_damping = detail::read_number(s, "constraint_damping", p.constraint_damping);
      p.grid_spacing = detail::read_number(s, "grid_spacing_m", p.grid_spacing);
      p.lead_distance_m = detail::read_number(s, "lead_distance_m", p.lead_distance_m);
      p.lead_time_s = detail::read_number(s, "lead_time_s", p.lead_time_s);
      p.orientation_damping.along = detail::read_number(s, "orientation_damping_along", p.orientation_damping.along);
      p.orientation_damping.across = detail::read_number(s, "orientation_damping_across", p.orientation_damping.across);
      p.orientation_damping.fade = detail::read_number(s, "orientation_damping_fade_rad", p.orientation_damping.fade);
      p.orientation_damping.ahead = detail::read_number(s, "orientation_damping_ahead", p.orientation_damping.ahead);
      p.orientation_stiffness.initial =
          detail::read_number(s, "orientation_stiffness_initial", p.orientation_stiffness.initial);
      p.orientation_stiffness.gain = detail::read_number(s, "orientation_stiffness_gain", p.orientation_stiffness.gain);
      p.orientation_stiffness.decay =
          detail::read_number(s, "orientation_stiffness_decay", p.orientation_stiffness.decay);
      p.orientation_stiffness.epsilon =
          detail::read_number(s, "orientation_stiffness_epsilon_rad", p.orientation_stiffness.epsilon);
      p.orientation_stiffness.max = detail::read_number(s, "orientation_stiffness_max", p.orientation_stiffness.max);
      p.max_torque_Nm = detail::read_number(s, "max_torque_Nm", p.max_torque_Nm);
      p.validate(cfg.file);
      return p;
    }
  };

  MinimalIntervention(const M& model, const Params& params)
      : model_(model), params_(params), reference_(params.reference, 0.001),
        orientation_reference_(params.reference, 0.001) {
    params_.validate();
    stiffness_ = params_.stiffness.initial;
    orientation_stiffness_ = params_.orientation_stiffness.initial;
  }

  void reset(const Input& first) noexcept override {
    mode_ = Mode::kFree;
    stiffness_ = params_.stiffness.initial;
    last_force_.setZero();
    blend_offset_.setZero();
    blend_start_s_ = first.time_s;
    axis_ = VecP::Unit(kPos - 1);
    reference_ = mic::DistanceReference(params_.reference, period_s(first));
    orientation_stiffness_ = params_.orientation_stiffness.initial;
    orientation_axis_ = Vector3::UnitZ();
    orientation_reference_ = mic::DistanceReference(params_.reference, period_s(first));
    weight_ = mic::WeightSupport{params_.weight.initial, 0.0};
  }

  Output update(const Input& in) noexcept override {
    Output out;
    const VecX& x = in.task.position;
    const VecX& xd = in.task.velocity;
    const VecP p = x.template head<kPos>();   // the position (all of x for a position task)
    const VecP v = xd.template head<kPos>();
    if (!x.allFinite() || !xd.allFinite() || !in.joint.position.allFinite()) {
      // A non-finite estimate: no force, and the mode, reference and K_x stay as they were
      // (the safety stage stops the robot on the sensor's fault).
      out.fault_bits |= kFaultNaN;
      return out;
    }
    const bool move = in.move.active && in.move.to.allFinite();
    const Mode mode = !move                                             ? Mode::kFree
                      : in.move.moving_target                           ? Mode::kTrack
                      : in.move.constrained && in.move.from.allFinite() ? Mode::kConstrained
                                                                        : Mode::kReach;
    // A new mode or target (or path): start the reference and the force blend.
    // (A moving target moves every tick: only entering the mode starts anything.)
    if (mode != mode_ || ((mode == Mode::kReach || mode == Mode::kConstrained) && in.move.to != target_) ||
        (mode == Mode::kConstrained && in.move.from != path_from_)) {
      if (mode == Mode::kReach || mode == Mode::kConstrained) target_ = in.move.to;
      if (mode == Mode::kTrack) track_primed_ = false;
      if (mode == Mode::kConstrained) path_from_ = in.move.from;
      if (mode == Mode::kReach) {
        const double t_m = std::isfinite(in.move.move_time_s) && in.move.move_time_s > 0.0 ? in.move.move_time_s
                                                                                           : params_.move_time_s;
        reference_ = mic::DistanceReference(params_.reference, period_s(in));
        reference_.start((target_position() - p).norm(), in.time_s, in.time_s + t_m);
        if constexpr (kPose) {
          // ϑ_h(t₀): the orientation's reference runs over the same t_m (002 eq. 13/14 for ϑ)
          orientation_reference_ = mic::DistanceReference(params_.reference, period_s(in));
          orientation_reference_.start(mic::relative_rotation(rotation_of(x), rotation_of(target_)).angle, in.time_s,
                                       in.time_s + t_m);
        }
        if constexpr (kVertical >= 0) start_height_ = p[kVertical];  // p_hz(t₀) of 002 eq. (19)
      }
      mode_ = mode;
      switch_pending_ = true;
    }
    const bool reaching = mode_ == Mode::kReach;
    bool hold_tick = false;
    VecX force = VecX::Zero();  // the wrench for a pose task: [F; τ]
    out.x_ref = in.x_ref;
    const VecP target_p = target_position();
    if (reaching) {
      const mic::Reference& ref = reference_.advance(in.time_s);
      // 002 eq. (17) first: the support of eq. (15) at t_k uses K_x(t_k), which holds this tick's lag.
      stiffness_ = mic::adapt_stiffness(stiffness_, (target_p - p).norm() - ref.distance, period_s(in),
                                        params_.stiffness);
      const mic::PositionSupport<kPos> s =
          mic::position_support<kPos>(p, v, target_p, ref, stiffness_, damping_behind(in.joint.position, p), axis_);
      if (s.finite) {
        axis_ = s.axis;
        force.template head<kPos>() = s.force;
        out.x_ref.template head<kPos>() = target_p - ref.distance * s.axis;  // the reference sphere (002 Fig. 2)
        out.stiffness.template head<kPos>() = stiffness_ * s.axis.cwiseProduct(s.axis);  // eq. (17)'s K_x (Fig. 8)
        if (s.behind) out.support_force.template head<kPos>() = s.axial_force * s.axis;
      } else {
        out.fault_bits |= kFaultNaN;
      }
      if constexpr (kPose) {
        // The orientation channel, 002 eq. (6)-(12), (15)-(17) for ϑ_h about φ_z.
        const mic::Reference& oref = orientation_reference_.advance(in.time_s);
        const Matrix3 r_hand = rotation_of(x), r_target = rotation_of(target_);
        const mic::RelativeRotation e = mic::relative_rotation(r_hand, r_target);
        orientation_stiffness_ = mic::adapt_stiffness(orientation_stiffness_, e.angle - oref.distance, period_s(in),
                                                      params_.orientation_stiffness);
        const mic::OrientationSupport o = mic::orientation_support(
            r_hand, xd.template tail<3>(), r_target, p, target_p, oref, orientation_stiffness_,
            orientation_damping_behind(in.joint.position, e.has_axis ? e.axis : orientation_axis_), orientation_axis_);
        if (o.finite) {
          orientation_axis_ = o.axis;
          force.template tail<3>() = o.torque;
          // the reference orientation: the target's turned back by ϑ_r about φ_z (R_e(ϑ_r)ᵀ R_t)
          out.x_ref.template tail<3>() =
              robots::rigid_handle::rotation_vector(Matrix3(Eigen::AngleAxisd(-oref.distance, o.axis) * r_target));
          out.stiffness.template tail<3>() = orientation_stiffness_ * o.axis.cwiseProduct(o.axis);
          if (o.behind) out.support_force.template tail<3>() = o.axial_torque * o.axis;
        } else {
          out.fault_bits |= kFaultNaN;
        }
      }
    } else if (mode_ == Mode::kTrack) {
      // 002 Fig. 11: the target moves along the task's path; the reference sphere of radius
      // d_r (the task's lead distance) travels with it, and eq. (12)-(17) act on the hand's
      // distance and velocity relative to the target.
      const double dt = period_s(in);
      const bool primed = track_primed_;
      // d_r: the task's (none, or not a distance: the last goal, or the law's own at the start),
      // followed by the Hoff-Arbib generator of 002 eq. (14) over lead_time_s ("the movement of
      // the reference posture is governed by the minimum jerk strategy"), so that neither a jump
      // of the task's lead nor the curvature's jump at a via point of a C¹ path steps the force.
      const bool task_lead = std::isfinite(in.move.lead_distance_m) && in.move.lead_distance_m >= 0.0;
      const double wanted = task_lead ? in.move.lead_distance_m
                            : primed  ? lead_gen_.goal()[0]
                                      : params_.lead_distance_m;
      if (!primed) {
        lead_gen_ = HoffArbibGenerator<1>(dt);
        lead_gen_.start(Vector1::Constant(wanted), Vector1::Constant(wanted), in.time_s, in.time_s);
      } else if (std::fabs(wanted - lead_gen_.goal()[0]) > 1e-9) {
        lead_gen_.set_goal(Vector1::Constant(wanted));
        lead_gen_.set_end_time(in.time_s + params_.lead_time_s);
      }
      while (lead_gen_.time() + 0.5 * lead_gen_.period() <= in.time_s) lead_gen_.step();
      const double lead = std::max(0.0, lead_gen_.state().position[0]);
      VecP v_target = primed ? VecP((in.move.to.template head<kPos>() - target_p) / dt) : VecP::Zero();
      if (v_target.norm() > kMaxTargetSpeed) {
        // A target that jumps is a new target (the task moved it, it did not travel): blend.
        v_target.setZero();
        switch_pending_ = true;
      }
      const double lead_rate = primed ? lead_gen_.state().velocity[0] : 0.0;
      target_ = in.move.to;
      const VecP tp = target_position();
      lead_ = lead;
      track_primed_ = true;
      // The first tick has no target velocity to difference yet: the force holds, and the
      // switch's blend starts on the next tick, from a support that knows it.
      if (!primed) hold_tick = true;
      const mic::Reference ref{lead, -lead_rate};  // the approach speed of the reference distance (eq. 12's sign)
      stiffness_ = mic::adapt_stiffness(stiffness_, (tp - p).norm() - lead, dt, params_.stiffness);
      const mic::PositionSupport<kPos> s =
          mic::position_support<kPos>(p, VecP(v - v_target), tp, ref, stiffness_,
                                      damping_behind(in.joint.position, p), axis_);
      if (s.finite) {
        axis_ = s.axis;
        force.template head<kPos>() = s.force;
        out.x_ref.template head<kPos>() = tp - lead * s.axis;
        out.stiffness.template head<kPos>() = stiffness_ * s.axis.cwiseProduct(s.axis);
        if (s.behind) out.support_force.template head<kPos>() = s.axial_force * s.axis;
      } else {
        out.fault_bits |= kFaultNaN;
      }
      if constexpr (kPose) force.template tail<3>() = orientation_medium(xd);  // (the orientation: the medium only)
    } else if (mode_ == Mode::kConstrained) {
      // 002 §3.2's third mode: held on the path (or grid) by an impedance, the viscous medium along it
      bool on_grid = false;  // (validate() allows a grid only in 2-D)
      mic::ConstraintForce<kPos> c;
      const VecP from_p = path_from_.template head<kPos>();
      if constexpr (kTask == 2) {
        on_grid = params_.grid_spacing > 0.0;
        if (on_grid) {
          c = mic::grid_constraint(p, v, from_p, params_.grid_spacing, params_.constraint_stiffness,
                                   params_.constraint_damping);
        }
      }
      if (!on_grid) {
        c = mic::path_constraint<kPos>(p, v, from_p, target_p, params_.constraint_stiffness,
                                       params_.constraint_damping);
      }
      force.template head<kPos>() = c.force - params_.damping.across * v;
      out.x_ref.template head<kPos>() = c.closest;
      out.stiffness.template head<kPos>() = c.stiffness;
      out.support_force.template head<kPos>() = c.force;
      if constexpr (kPose) force.template tail<3>() = orientation_medium(xd);  // (the orientation: the medium only)
    } else {
      force.template head<kPos>() = -params_.damping.across * v;  // free: the viscous medium
      if constexpr (kPose) force.template tail<3>() = orientation_medium(xd);
    }
    if constexpr (kVertical >= 0) {
      if (params_.weight.enabled) {
        // 002 eq. (18)-(21): in every mode; the feedback part only while a reference exists.
        const double h_ref = reaching ? mic::reference_height(start_height_, target_[kVertical],
                                                               reference_.reference().distance,
                                                               reference_.start_distance())  // eq. (19)
                                       : p[kVertical];
        weight_ = mic::step_weight_support(weight_, reaching, h_ref - p[kVertical], v[kVertical], period_s(in),
                                           params_.weight);
        force[kVertical] += weight_.force();  // up, at the handle (an end-effector robot: eq. 22-23 with λ_w = 1)
        out.support_force[kVertical] += weight_.force();
      }
    }
    if (hold_tick) {
      force = last_force_;  // (switch_pending_ stays set: the blend starts next tick)
    } else if (switch_pending_) {
      blend_offset_ = last_force_ - force;
      blend_start_s_ = in.time_s;
      switch_pending_ = false;
    }
    if (params_.switch_blend_s > 0.0 && !hold_tick) {
      const double f = 1.0 - (in.time_s - blend_start_s_) / params_.switch_blend_s;
      if (f > 0.0) force += f * blend_offset_;
    }
    // |F| ≤ max_force_N (and |τ| ≤ max_torque_Nm for a pose), directions kept
    const double raw_norm = force.template head<kPos>().norm();
    force.template head<kPos>() = mic::limit_norm<kPos>(VecP(force.template head<kPos>()), params_.max_force_N);
    const double limited = raw_norm > 0.0 && std::isfinite(raw_norm) ? force.template head<kPos>().norm() / raw_norm
                                                                      : 1.0;
    out.support_force.template head<kPos>() *= limited;
    if constexpr (kPose) {
      const double raw_torque = force.template tail<3>().norm();
      force.template tail<3>() = mic::limit_norm<3>(Vector3(force.template tail<3>()), params_.max_torque_Nm);
      if (raw_torque > 0.0 && std::isfinite(raw_torque)) {
        out.support_force.template tail<3>() *= force.template tail<3>().norm() / raw_torque;
      }
    }
    const Vector<kDof> tau_force = jacobian(model_, in.joint.position).transpose() * force;
    const Vector<kDof> tau_gravity =
        params_.gravity_compensation ? gravity(model_, in.joint.position) : Vector<kDof>::Zero();
    // The force scaled (direction kept) so that no joint asks for more than its peak torque:
    // the safety stage would refuse it (torque_limit) and stop the robot.
    const double scale = torque_scale(tau_force, tau_gravity);
    force *= scale;
    out.support_force *= scale;  // the support as it is applied
    last_force_ = force;
    out.tau_joint = scale * tau_force + tau_gravity;
    if (!out.tau_joint.allFinite()) {
      out.tau_joint.setZero();
      last_force_.setZero();
      out.fault_bits |= kFaultNaN;
    }
    if (!out.x_ref.allFinite()) out.x_ref = VecX::Zero();
    return out;
  }

  const Params& params() const noexcept { return params_; }
  double stiffness() const noexcept { return stiffness_; }
  const mic::DistanceReference& reference() const noexcept { return reference_; }
  /// A pose task's orientation channel: eq. (17)'s K_ϑ and the reference angle ϑ_r (constant for a position task).
  double orientation_stiffness() const noexcept { return orientation_stiffness_; }
  const mic::DistanceReference& orientation_reference() const noexcept { return orientation_reference_; }
  bool reaching() const noexcept { return mode_ == Mode::kReach; }
  bool constrained() const noexcept { return mode_ == Mode::kConstrained; }
  bool tracking() const noexcept { return mode_ == Mode::kTrack; }
  /// The arm-weight support of the last tick, 002 eq. (18) (zero unless Params::weight.enabled).
  const mic::WeightSupport& weight_support() const noexcept { return weight_; }

 private:
  /// The target's position (all of it for a position task).
  VecP target_position() const noexcept { return target_.template head<kPos>(); }
  /// R = exp([r]×) of a pose's rotation vector (x's last three).
  static Matrix3 rotation_of(const VecX& pose) noexcept {
    if constexpr (kPose) {
      return robots::rigid_handle::rotation(Vector3(pose.template tail<3>()));
    } else {
      (void)pose;
      return Matrix3::Identity();
    }
  }
  /// The viscous medium on the orientation: −K_d⊥ ω (a pose task's free, constrained and moving-target modes).
  Vector3 orientation_medium(const VecX& twist) const noexcept {
    if constexpr (kPose) {
      return -params_.orientation_damping.across * Vector3(twist.template tail<3>());
    } else {
      (void)twist;
      return Vector3::Zero();
    }
  }

  /// The axial damping behind the reference: at least 2ζ√(K_x m_ψ) along ψ_z (Params::damping_ratio).
  mic::AxisDamping damping_behind(const Vector<kDof>& q, const VecP& p) const noexcept {
    mic::AxisDamping damping = params_.damping;
    if (params_.damping_ratio > 0.0) {
      VecX axis = VecX::Zero();
      axis.template head<kPos>() = mic::direction_to<kPos>(p, target_position(), axis_);
      const double m_axis = axis.dot(task_inertia(model_, q) * axis);
      const double critical = 2.0 * params_.damping_ratio * std::sqrt(std::max(0.0, stiffness_ * m_axis));
      if (std::isfinite(critical)) damping.along = std::max(damping.along, critical);
    }
    return damping;
  }
  /// The same for the orientation: about φ_z at least 2ζ√(K_ϑ I_φ), I_φ the inertia about the axis.
  mic::AxisDamping orientation_damping_behind(const Vector<kDof>& q, const Vector3& phi_z) const noexcept {
    mic::AxisDamping damping = params_.orientation_damping;
    if constexpr (kPose) {
      if (params_.damping_ratio > 0.0) {
        VecX axis = VecX::Zero();
        axis.template tail<3>() = phi_z;
        const double i_axis = axis.dot(task_inertia(model_, q) * axis);
        const double critical =
            2.0 * params_.damping_ratio * std::sqrt(std::max(0.0, orientation_stiffness_ * i_axis));
        if (std::isfinite(critical)) damping.along = std::max(damping.along, critical);
      }
    } else {
      (void)q;
      (void)phi_z;
    }
    return damping;
  }

  /// The largest s in [0, 1] with |s·τ_F,i + g_i| ≤ τ_peak,i on every joint (0 when gravity alone exceeds one).
  double torque_scale(const Vector<kDof>& tau_force, const Vector<kDof>& tau_gravity) const noexcept {
    double s = 1.0;
    for (int i = 0; i < kDof; ++i) {
      const double lim = model_.limits.torque_bound(i);  // the safety stage's torque limit
      if (!std::isfinite(lim) || tau_force[i] == 0.0) continue;
      const double room = (tau_force[i] > 0.0 ? lim - tau_gravity[i] : lim + tau_gravity[i]) / std::fabs(tau_force[i]);
      s = std::min(s, std::max(0.0, room));
    }
    return std::isfinite(s) ? s : 0.0;
  }

  static double period_s(const Input& in) noexcept {
    const double dt = in.period.count();
    return std::isfinite(dt) && dt > 0.0 && dt < 1.0 ? dt : 0.001;
  }

  M model_;
  Params params_;
  mic::DistanceReference reference_;
  double stiffness_ = 0.0;
  enum class Mode : std::uint8_t { kFree, kReach, kConstrained, kTrack };
  Mode mode_ = Mode::kFree;
  bool switch_pending_ = false;
  VecX target_ = VecX::Zero();
  VecX path_from_ = VecX::Zero();
  VecP axis_ = VecP::Unit(kPos - 1);
  mic::DistanceReference orientation_reference_;
  double orientation_stiffness_ = 0.0;
  Vector3 orientation_axis_ = Vector3::UnitZ();  // φ_z of the last tick (the fallback at ϑ = 0)
  VecX last_force_ = VecX::Zero();
  VecX blend_offset_ = VecX::Zero();
  double blend_start_s_ = 0.0;
  double start_height_ = 0.0;
  double lead_ = 0.0;          // the moving target's d_r on the last tick
  HoffArbibGenerator<1> lead_gen_{};  // d_r toward the task's lead (002 eq. 14)
  bool track_primed_ = false;  // a last tick's target and d_r to difference (kTrack)
  mic::WeightSupport weight_{};
};

/// The law's entry in the factory's table (laws.hpp).
struct MicLaw {
  static constexpr const char* kName = "mic";
  // Assistive: it does work on the hand by design (the assistance), so the
  // passivity layer observes it but never damps it (factory.hpp, law_supplies_energy).
  static constexpr bool kSuppliesEnergy = true;
  static constexpr const char* kDescription =
      "minimal-intervention controller: support toward the target only while the hand lags the minimum-jerk "
      "reference distance, adaptive stiffness and arm-weight support, the patient's own path (002 eq. 2-24)";
  template <RobotModel M>
  using Type = MinimalIntervention<M>;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_CONTROLLERS_INSTANCES_MINIMAL_INTERVENTION(EXT, M) EXT template class MinimalIntervention<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_CONTROLLERS_INSTANCES_MINIMAL_INTERVENTION, extern)

}  // namespace backdrive::controllers
