#pragma once
// The planar five-bar linkage (MIT-MANUS, 000 eq. (2)).
//
// Two actuated proximal links turn about base joints B₁, B₂ (a distance
// d = |B₂ − B₁| ≥ 0 apart); distal link i turns about the proximal tip P_i; the
// two distal links meet at the loop-closure point C. The handle H is a point
// fixed to distal link 1 (at C for the textbook five-bar, on an extension of
// the forearm for MIT-MANUS).
//
//   θ_i = q_i + offset_i                 absolute angle of B_i → P_i
//   P_i = B_i + a_i·e(θ_i)               e(α) = (cos α, sin α)
//   C   = P₁ + b₁·e(φ₁) = P₂ + b₂·e(φ₂)  loop closure; φ_i absolute angle of P_i → C
//   H   = P₁ + R(φ₁)·h                   h: the handle in the distal-1 frame
//
// MIT-MANUS is the coaxial (d = 0) parallelogram case: a₁ = b₂ (upper arm and
// connecting rod), a₂ = b₁ (crank and forearm tail), so φ₁ = θ₂ and φ₂ = θ₁
// identically and H = l₁e(q₁) + l₂e(q₂) with q₂ the forearm's absolute angle:
// each motor drives one link's absolute angle.
//
// Dynamics (000 eq. (2), in the form of model.hpp):
//   B(q)q̈ + C(q,q̇)q̇ + f(q,q̇) + g(q) = τ + Jᵀ(q)F_e
// with, summed over the four links k (point-velocity Jacobian J_k of the link's
// centre of mass, angular Jacobian j_k = ∂ψ_k/∂q) and the motor rotors,
//   B = Σ m_k J_kᵀJ_k + I_k j_kᵀj_k + diag(I_rotor)
//   C = Σ m_k J_kᵀJ̇_k + I_k j_kᵀj̇_k        (so that Ḃ − 2C is skew-symmetric)
//   g = −Σ m_k J_kᵀ g_world                 (g_world: gravity's component in the plane)
// The closed chain enters through dφ/dq = K⁻¹R from differentiating the loop
// closure: [b₁e⊥(φ₁)  −b₂e⊥(φ₂)]·φ̇ = [−a₁e⊥(θ₁)  a₂e⊥(θ₂)]·q̇.
//
// Singularities: of the first kind where σ_min(J) → 0 (a proximal/distal pair
// aligned, or the MANUS elbow straight), of the second kind where the distal
// links align (sin(φ₂ − φ₁) → 0, K singular; never for the parallelogram).
// Every function stays finite there; singularity() reports them.
//
// All functions are pure, noexcept and allocation-free. They are defined in
// src/robots/five_bar.cpp, compiled once into libbackdrive (docs/architecture.md,
// "Compiled once").

#include "backdrive/robots/friction.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/planar.hpp"

#include <array>
#include <cmath>

namespace backdrive::robots {

enum class FiveBarLoop : int {
  kGeneral = 0,        // C from the intersection of two circles, branch `assembly`
  kParallelogram = 1,  // coaxial, a₁ = b₂, a₂ = b₁: φ₁ = θ₂, φ₂ = θ₁
};

struct FiveBar {
  static constexpr int kDof = 2;
  static constexpr int kTaskDim = 2;

  // --- geometry (world = base frame; the plane of motion is its x-y plane)
  std::array<Vector2, 2> base{Vector2::Zero(), Vector2::Zero()};  // B_i, m
  Vector2 proximal_length = Vector2::Zero();                      // a_i = |P_i − B_i|, m
  Vector2 proximal_offset = Vector2::Zero();                      // θ_i = q_i + offset_i, rad
  Vector2 distal_length = Vector2::Zero();                        // b_i = |C − P_i|, m
  Vector2 handle = Vector2::Zero();                               // H in the distal-1 frame, m
  FiveBarLoop loop = FiveBarLoop::kGeneral;
  int assembly = 1;                    // general loop: C left (+1) or right (−1) of P₁→P₂
  std::array<int, 2> ik_branch{1, 1};  // [0]: P₁ left (+1)/right (−1) of B₁→H;
                                       // [1]: P₂ left/right of B₂→C (general loop only)

  // --- inertia. Frames: proximal i has origin B_i and x along B_i→P_i;
  //     distal i has origin P_i and x along P_i→C.
  std::array<PlanarBody, 2> proximal{};
  std::array<PlanarBody, 2> distal{};       // the handle's own mass is part of distal[0]
  Vector2 rotor_inertia = Vector2::Zero();  // kg·m², about the actuated axes
  Vector2 gravity_world = Vector2::Zero();  // m/s², gravity's in-plane component

  // --- losses, limits, drives
  std::array<JointFriction, 2> joint_friction{};    // N·m, N·m·s/rad, per actuated joint
  ActuatorLimits<2> limits{};                       // N·m, rad, rad/s
  Vector2 torque_constant = Vector2::Zero();        // N·m/A (0: not given)
  Vector2 workspace_min = Vector2::Constant(-1.0);  // task-space box, m
  Vector2 workspace_max = Vector2::Constant(1.0);

  // --- singularity thresholds
  double singular_sigma_min = 1e-3;     // m/rad: σ_min(J) below this is singular
  double singular_loop_sin_min = 1e-2;  // |sin(φ₂ − φ₁)| below this is singular (general loop)
};

namespace five_bar_detail {

using RowVector2 = Eigen::Matrix<double, 1, 2>;

/// Everything the configuration q fixes.
struct Pose {
  Vector2 theta = Vector2::Zero();                                 // θ_i
  std::array<Vector2, 2> elbow{Vector2::Zero(), Vector2::Zero()};  // P_i
  Vector2 phi = Vector2::Zero();                                   // φ_i
  Vector2 closure = Vector2::Zero();                               // C
  bool closed = true;                                              // the loop can be assembled at q
  double loop_sin = 1.0;                // sin(φ₂ − φ₁); 1 for the parallelogram
  Matrix2 dphi_dq = Matrix2::Zero();    // A = ∂φ/∂q
  Matrix2 k_inverse = Matrix2::Zero();  // K⁻¹ (regularised at the singularity)
};

/// K⁻¹ with the determinant regularised, det/(det² + μ²): exact away from the
/// singularity, finite (→ 0) at it.
Matrix2 regularised_inverse(const Matrix2& k, double scale) noexcept;

Pose pose(const FiveBar& m, const Vector2& q) noexcept;

/// Ȧ = d/dt ∂φ/∂q = K⁻¹(Ṙ − K̇A), from differentiating K·A = R.
Matrix2 dphi_dq_dot(const FiveBar& m, const Pose& p, const Vector2& qd) noexcept;

/// Position, velocity Jacobians and their time derivatives of a point fixed to
/// one link (0, 1: proximal links; 2, 3: distal links).
struct PointKinematics {
  Vector2 position = Vector2::Zero();
  Matrix2 jp = Matrix2::Zero();          // ∂position/∂q
  RowVector2 jpsi = RowVector2::Zero();  // ∂(link angle)/∂q
  Matrix2 jp_dot = Matrix2::Zero();
  RowVector2 jpsi_dot = RowVector2::Zero();
};

PointKinematics point_kinematics(const FiveBar& m, const Pose& p, int link, const Vector2& local,
                                 const Vector2& qd, const Matrix2& a_dot) noexcept;

const PlanarBody& body(const FiveBar& m, int link) noexcept;

/// 2x2 smallest singular value, closed form.
double sigma_min(const Matrix2& j) noexcept;

/// The coaxial parallelogram (MIT-MANUS) in closed form. Every link turns with
/// θ₁ or θ₂ (proximal i with θ_i, distal i with φ_i = θ_(3−i)), so with
/// δ = θ₂ − θ₁, e_i = e(θ_i), R_i = R(θ_i), a_i the proximal lengths, c the
/// centres of mass in their link frames and h the handle in the forearm frame:
///   H = B₁ + a₁e₁ + R₂h,          J = [a₁e₁⊥, (R₂h)⊥],   J̇ = [−a₁θ̇₁e₁, −θ̇₂R₂h]
///   B = [[b₁₁, b₁₂(δ)], [b₁₂(δ), b₂₂]]    (000 eq. 2, summed over the four links)
///     b₁₁ = I_r1 + I_o(prox 1) + m_d1 a₁² + I_o(dist 2),  b₂₂ = I_r2 + I_o(prox 2) + m_d2 a₂² + I_o(dist 1)
///     b₁₂ = A cos δ + S sin δ,  A = m_d1 a₁ c_d1,x + m_d2 a₂ c_d2,x,  S = m_d2 a₂ c_d2,y − m_d1 a₁ c_d1,y
///   C = [[0, b₁₂′θ̇₂], [−b₁₂′θ̇₁, 0]] (the Christoffel form; Ḃ − 2C is skew),
///     b₁₂′ = db₁₂/dδ = S cos δ − A sin δ,   C·q̇ = (b₁₂′θ̇₂², −b₁₂′θ̇₁²)
///   g = −(g_w·(R₁M₁)⊥, g_w·(R₂M₂)⊥),  M₁ = m_p1 c_p1 + m_d1 (a₁, 0) + m_d2 c_d2,
///                                       M₂ = m_p2 c_p2 + m_d2 (a₂, 0) + m_d1 c_d1
/// (indices 1, 2 here are the code's 0, 1). Equal to the general link sums
/// to rounding (tests/unit/test_robot_five_bar.cpp).
struct ParallelogramTerms {
  Vector2 position = Vector2::Zero();
  Matrix2 jacobian = Matrix2::Zero();
  Matrix2 mass_matrix = Matrix2::Zero();
  double b12_prime = 0.0;            // db₁₂/dδ
  Vector2 gravity = Vector2::Zero();  // g(q)
};

/// b₁₁, b₂₂, A and S of the closed forms (constants of the model).
struct ParallelogramInertia {
  double b11, b22, big_a, big_s;
};
ParallelogramInertia parallelogram_inertia(const FiveBar& m) noexcept;
/// B from cos δ, sin δ.
Matrix2 parallelogram_mass(const ParallelogramInertia& k, double cd, double sd) noexcept;
/// g from the joints' cos and sin (zero without in-plane gravity).
Vector2 parallelogram_gravity(const FiveBar& m, double c1, double s1, double c2, double s2) noexcept;

/// H and J from the joints' cos and sin (H = B₁ + a₁e₁ + R₂h, J = [a₁e₁⊥, (R₂h)⊥]).
void parallelogram_handle(const FiveBar& m, double c1, double s1, double c2, double s2, Vector2* position,
                          Matrix2* jacobian) noexcept;

/// cos and sin of both joints' absolute angles θ_i = q_i + offset_i, at q.
struct JointTrig {
  Vector2 q = Vector2::Zero();
  double c1 = 1.0, s1 = 0.0, c2 = 1.0, s2 = 0.0;
};
JointTrig joint_trig(const FiveBar& m, const Vector2& q) noexcept;
/// cos and sin of α + d from those of α (c0, s0): the angle-sum identity with
/// cos d and sin d from their Taylor series, which for |d| <= 0.01 rad leave
/// out terms below 3e-24 (exact to double rounding); a larger d calls std::cos/sin.
void turn_by(double c0, double s0, double alpha_plus_d, double d, double* c, double* s) noexcept;
/// The joints' cos and sin at q from those at a nearby pose (the plant's RK4
/// stages, all within h·|q̇| of the substep's start): two std::sin/cos pairs
/// fewer per stage, equal to joint_trig(m, q) to rounding.
JointTrig joint_trig_near(const FiveBar& m, const JointTrig& near, const Vector2& q) noexcept;

/// Every term from the joints' cos and sin and the model's constants k.
ParallelogramTerms parallelogram_terms(const FiveBar& m, const JointTrig& trig,
                                       const ParallelogramInertia& k) noexcept;
/// Every term at q from one sin/cos pair per joint.
ParallelogramTerms parallelogram_terms(const FiveBar& m, const Vector2& q) noexcept;

/// db₁₂/dδ at q.
double parallelogram_b12_prime(const FiveBar& m, const Vector2& q) noexcept;

/// Handle position and Jacobian only.
void parallelogram_kinematics(const FiveBar& m, const Vector2& q, Vector2* position, Matrix2* jacobian) noexcept;

}  // namespace five_bar_detail

Vector2 forward_kinematics(const FiveBar& m, const Vector2& q) noexcept;

Matrix2 jacobian(const FiveBar& m, const Vector2& q) noexcept;

Matrix2 jacobian_dot(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept;

/// The general link sums of B, C (any loop; the parallelogram's closed forms
/// above are checked against them).
namespace five_bar_detail {
Matrix2 mass_matrix_by_links(const FiveBar& m, const Vector2& q) noexcept;
Matrix2 coriolis_matrix_by_links(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept;
Vector2 gravity_by_links(const FiveBar& m, const Vector2& q) noexcept;
}  // namespace five_bar_detail

Matrix2 mass_matrix(const FiveBar& m, const Vector2& q) noexcept;

Matrix2 coriolis_matrix(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept;

Vector2 coriolis(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept;

Vector2 gravity(const FiveBar& m, const Vector2& q) noexcept;

double potential_energy(const FiveBar& m, const Vector2& q) noexcept;

Vector2 friction(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept;

SingularityInfo singularity(const FiveBar& m, const Vector2& q) noexcept;

/// Joint angles that put the handle at x, on the branches m.ik_branch. Not ok
/// when x is out of reach (q then stretches towards x) or the pose is singular.
/// Angles are wrapped to within π of the middle of the joint limits.
IkResult<2> inverse_kinematics(const FiveBar& m, const Vector2& x) noexcept;

}  // namespace backdrive::robots
