#pragma once
// Identification of a robot's dynamics from a logged run, with Ceres
// (backdrive-sysid LOG --model vertical|motus|manus; docs/identification.md).
//
// Input: the sampled signals of one run as the device measured them, nothing
// else (RunSamples: the raw encoder positions, the measured motor torque, the
// F/T reading rotated to the world frame, the sample period, where the run has
// gaps) and the model STRUCTURE, i.e. the robot's kinematics (a
// robots::ScrewModule, CartesianBelt or FiveBar of which only the lead, the
// geometry and the joint offsets are read, never an inertia or a friction
// value). The plant's parameters are what is identified.
//
// Equation (joint space, model.hpp), with the plant's parameters unknown:
//   B(q)q̈ + C(q,q̇)q̇ + f(q̇) + g = k·τ_meas + Jᵀ(q)(F_meas − b)
// k the torque-constant scale, b the F/T bias, f = F_c·sgn(q̇) + F_v·q̇ per
// joint. It is linear in the inertial, friction, gravity and bias parameters θ:
//   φ(q, q̇, q̈)ᵀθ = k·τ_meas + Jᵀ F_meas.
// The structures:
//   vertical (ScrewModule), at the nut: z = r q, F = τ/r (r = lead/2π), J = 1:
//     M z̈ + F_c sgn ż + F_v ż + G = k F + F_ft                 θ = (M, F_c, F_v, G)
//     (G, the weight, and the F/T bias are both constant: only their sum is
//     in the equation, so ft_bias comes from a free handle's mean reading)
//   motus (CartesianBelt), per belt axis i (J = I, joints in m, efforts in N):
//     M_i q̈_i + F_c,i sgn q̇_i + F_v,i q̇_i + b_i = k τ_i + F_ft,i    θ = (M_x, M_y, F_c.., F_v.., b_x, b_y)
//   manus (FiveBar, coaxial parallelogram, absolute joint angles):
//     B = [[b₁₁, b₁₂(δ)], [b₁₂(δ), b₂₂]], b₁₂ = A cos δ + S sin δ, δ = θ₂ − θ₁,
//     C q̇ = (b₁₂′ θ̇₂², −b₁₂′ θ̇₁²), b₁₂′ = S cos δ − A sin δ (five_bar.hpp's
//     parallelogram_terms): the four base inertial parameters (b₁₁, b₂₂, A, S)
//     of any rigid-body parallelogram, per joint F_c, F_v, and b (through Jᵀ).
//
// Method (Gautier's filtered, decimated regression):
//   1. every raw signal (q, τ, F) passes the same zero-phase pre-filter
//      (ZeroPhaseLowPass: the project's LowPass forward and backward, twice,
//      −3 dB at prefilter_hz); q̇, q̈, τ̇, Ḟ by central differences;
//   2. the regressor φ (its nonlinear terms: sgn q̇, cos δ·q̈, q̇²) and the
//      measured side are built per sample from the pre-filtered signals, then
//      every column of both sides passes the same zero-phase low-pass at
//      cutoff_hz: a linear term sees the same filter on both sides of the
//      equation, so the filter's gain and (zero) phase cancel;
//   3. a sample is used for joint j only when |q̇_j| ≥ min_speed over the
//      whole span the filters reach (ZeroPhaseLowPass::reach_samples of both): the plant's
//      friction has a Stribeck peak at low speed and a smooth sign change that
//      the model lacks, and this keeps them out of every used sample (the
//      threshold should be about 3 × the Stribeck velocity; exp(−9) of the
//      peak is left);
//   4. decimation to about 4 × cutoff_hz;
//   5. the timing of the measured torque and of the F/T reading against the
//      encoders is not assumed: τ_true(t) = τ_meas(t + δ_τ), F_true(t) =
//      F_meas(t + δ_F), to first order τ_meas + δ_τ τ̇_meas (a current loop's
//      sample-and-hold shifts the sampled torque by a fraction of a tick, an
//      F/T sensor's own low-pass delays its reading): δ_τ and δ_F are fitted;
//   6. start: the linear least-squares solution (k = 1, δ = 0); per joint the
//      residuals are scaled by their robust σ (1.4826·MAD) from it;
//   7. Ceres: one residual per used sample and joint
//      (AutoDiffCostFunction), Huber loss at huber_scale robust σ, bounds on
//      every parameter, dense QR Levenberg-Marquardt;
//   8. errors in variables: the encoder's quantization noise (Δ²/12, Δ the
//      smallest step of the raw positions) passes the filters and the
//      differences into q̈ and q̇ and biases least squares towards zero (an
//      inertia by var(noise)/var(q̈): 0.04 % on CBM-Motus' 20 µm counts); the
//      first-order correction θ += A⁻¹ Σ_i w_i² Σ_n,i θ is applied, with the
//      noise's variance propagated through the same filters;
//   9. standard deviations: ceres::Covariance (the inverse Gauss-Newton
//      Hessian A⁻¹ at the solution) times the residuals' spread: the
//      Newey-West estimate A⁻¹ (Σ_k w_k Γ_k) A⁻¹ over the decimated samples'
//      scores g_t = Σ_j J_tjᵀ ψ(r_tj) (Bartlett weights, lag L = 4(N/100)^(2/9)):
//      for independent residuals it is the covariance scaled by the residual
//      variance; the filtered residuals are correlated over a few samples,
//      and this widens the standard deviations accordingly.
//
// Identifiability:
//   - torque scale k: with a free handle (F = 0) every term of the equation
//     scales with k, so k cannot be told apart from the inertia, friction and
//     gravity together; it is fixed at 1 (the reported values are then in
//     the units of the drive's torque constant). When a hand acts on the
//     handle and the F/T sensor measures it, the F/T reading sets the
//     absolute scale and k is fitted; if the fit with k free is singular
//     (the sensor saw too little force) k and δ_F are fixed and the fit
//     repeated, with a note saying so;
//   - F/T bias: with a free handle its mean reading is the bias (reported with
//     the standard deviation of the mean); otherwise it is fitted where the
//     model has no other constant term (motus, manus: horizontal tables) and
//     cannot be told from the gravity load on the vertical module;
//   - δ_F needs a force at the handle: fixed at 0 with a free handle.
//
// Header-only; needs Ceres. Depends on the core alone. Not for the real-time thread.

#include "backdrive/filters.hpp"
#include "backdrive/robots/cartesian_belt.hpp"
#include "backdrive/robots/five_bar.hpp"
#include "backdrive/robots/screw_module.hpp"
#include "backdrive/types.hpp"

#include <Eigen/QR>
#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace backdrive::identification {

/// The signals of one run, sample by sample, as the device measured them.
template <int Dof, int TaskDim>
struct RunSamples {
  double period_s = 1e-3;                        // sample period [s]
  std::vector<Vector<Dof>> joint_position;       // raw encoder [rad or m]
  std::vector<Vector<Dof>> motor_torque;         // measured actuator effort [N·m or N]
  std::vector<Vector<TaskDim>> force_world;      // F/T reading in the world frame (bias included) [N]
  std::vector<std::size_t> segment_starts;       // first sample of each gap-free stretch (empty: one)
  std::size_t size() const noexcept { return joint_position.size(); }
};

struct DynamicsFitOptions {
  double cutoff_hz = 15.0;      // the low-pass of both sides of the regression (−3 dB)
  double prefilter_hz = 60.0;   // the pre-filter of every raw signal (−3 dB)
  double min_speed = -1.0;      // |q̇| below which a sample is not used [m/s or rad/s]; < 0: the model's default
  bool free_handle = false;     // nothing touches the handle: F/T = bias + noise
  double huber_scale = 3.0;     // Huber loss threshold, in robust σ of the start's residuals
  int decimation = 0;           // keep every n-th sample; 0: about 4 × cutoff_hz
  int max_iterations = 100;
};

struct FitParameter {
  std::string name;   // e.g. inertia_kg
  std::string unit;   // e.g. kg
  double value = 0.0;
  double std = 0.0;   // standard deviation; 0 when fixed
  bool fixed = false;
  std::string note;   // why fixed, or where it comes from
  double quantization_correction = 0.0;  // what the errors-in-variables correction added (included in value)
};

struct DynamicsFit {
  std::string model;
  std::vector<FitParameter> parameters;
  double residual_rms = 0.0;              // over every used residual [N or N·m]
  std::vector<double> residual_rms_joint;
  std::string residual_unit;
  std::size_t samples_total = 0;          // samples in the run
  std::size_t samples_used = 0;           // decimated samples that enter the fit (one joint or more)
  std::size_t residuals = 0;              // residuals (sample, joint) in the fit
  int decimation = 1;
  double min_speed = 0.0;
  std::string speed_unit;
  double cutoff_hz = 0.0;
  double prefilter_hz = 0.0;
  double huber_scale = 0.0;
  std::vector<double> robust_sigma;       // per joint, the Huber loss's unit [N or N·m]
  std::vector<double> encoder_quantum;    // per joint, the smallest step of the raw positions [m or rad]
  std::vector<double> quantization_correction;  // per parameter of the fit vector (θ, k, δ_τ, δ_F)
  int newey_west_lag = 0;
  double std_widening = 1.0;              // mean ratio of the Newey-West to the plain scaled std
  int iterations = 0;
  bool converged = false;
  bool covariance_ok = false;
  std::string report;                     // Ceres' brief report
  double fit_time_s = 0.0;                // this function's wall time
  const FitParameter* find(const std::string& name) const {
    for (const auto& p : parameters) {
      if (p.name == name) return &p;
    }
    return nullptr;
  }
};

/// A zero-phase low-pass for offline use: the project's LowPass
/// (include/backdrive/filters.hpp) run forward and then backward over the
/// data, `passes` times, each section at the cutoff that puts the whole
/// chain's −3 dB point at `cutoff_hz` (exactly, for the discrete filter).
class ZeroPhaseLowPass {
 public:
  ZeroPhaseLowPass(double cutoff_hz, double period_s, int passes = 2)
      : passes_(passes), period_s_(period_s) {
    if (!(cutoff_hz > 0.0) || !(period_s > 0.0) || passes < 1) {
      throw std::invalid_argument("ZeroPhaseLowPass: cutoff, period and passes must be positive");
    }
    // Each pass has |H|² = a² / (1 − 2b cos ω + b²) (LowPass: y += a(u − y), b = 1 − a); the chain
    // has |H|^(2·passes). Solve |H(ω_c)|² = g = 2^(−1/(2·passes)) for b, then the section's cutoff
    // from a = dt/(dt + τ), τ = 1/(2π f).
    const double g = std::pow(2.0, -1.0 / (2.0 * passes));
    const double c = std::cos(2.0 * 3.141592653589793 * cutoff_hz * period_s);
    const double p = 1.0 - g * c;
    const double b = (p - std::sqrt(std::max(0.0, p * p - (1.0 - g) * (1.0 - g)))) / (1.0 - g);
    const double a = 1.0 - b;
    const double tau = period_s * b / a;
    section_hz_ = 1.0 / (2.0 * 3.141592653589793 * tau);
  }
  /// Filters x[begin, end) in place.
  template <int N>
  void apply(std::vector<Vector<N>>& x, std::size_t begin, std::size_t end) const {
    for (int p = 0; p < passes_; ++p) {
      LowPass<N> forward(section_hz_);
      for (std::size_t i = begin; i < end; ++i) x[i] = forward.update(x[i], period_s_);
      LowPass<N> backward(section_hz_);
      for (std::size_t i = end; i-- > begin;) x[i] = backward.update(x[i], period_s_);
    }
  }
  double section_cutoff_hz() const noexcept { return section_hz_; }
  /// Samples beyond which the impulse response is below 0.1 % of its area on
  /// either side: 5 section time constants per pass (two passes: 10 τ, where
  /// the two forward sections' tail (1 + 10)e⁻¹⁰ is 0.05 %).
  std::size_t reach_samples() const noexcept {
    const double tau = 1.0 / (2.0 * 3.141592653589793 * section_hz_);
    return static_cast<std::size_t>(std::ceil(5.0 * passes_ * tau / period_s_));
  }

 private:
  int passes_;
  double period_s_;
  double section_hz_ = 0.0;
};

namespace dynamics_detail {

struct ParameterInfo {
  const char* name;
  const char* unit;
  double lower;
  double upper;
  double start_scale;  // a typical magnitude (the LS start is used; this bounds nothing)
};

inline double sign(double v) noexcept { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

/// The vertical module at the nut (robots::ScrewModule).
struct VerticalStructure {
  static constexpr int kDof = 1;
  static constexpr int kTask = 1;
  static constexpr int kLin = 4;  // M, F_c, F_v, G
  static constexpr int kBias = -1;  // no F/T bias in θ (it adds to G)
  static constexpr const char* kName = "vertical";
  static constexpr const char* kEffortUnit = "N";
  static constexpr const char* kSpeedUnit = "m/s";
  static constexpr double kDefaultMinSpeed = 0.05;  // m/s at the nut
  double ratio = 0.0;  // r = lead / 2π [m/rad]

  explicit VerticalStructure(const robots::ScrewModule& m) : ratio(m.ratio()) {}
  double position_scale(int) const noexcept { return ratio; }
  double effort_scale(int) const noexcept { return 1.0 / ratio; }
  Matrix<kTask, kDof> jacobian(const Vector<kDof>&) const noexcept { return Matrix<kTask, kDof>::Identity(); }
  Vector<kLin> regressor(int, const Vector<kDof>&, const Vector<kDof>& qd, const Vector<kDof>& qdd,
                         const Matrix<kTask, kDof>&) const noexcept {
    Vector<kLin> phi;
    phi << qdd[0], sign(qd[0]), qd[0], 1.0;
    return phi;
  }
  static std::array<ParameterInfo, kLin> parameters() {
    return {{{"inertia_kg", "kg", 0.0, 1e3, 1.0},
             {"coulomb_N", "N", 0.0, 1e3, 1.0},
             {"viscous_N_s_per_m", "N·s/m", 0.0, 1e4, 1.0},
             {"gravity_N", "N", -1e4, 1e4, 1.0}}};
  }
};

/// CBM-Motus: two belt axes, J = I (robots::CartesianBelt).
struct CartesianStructure {
  static constexpr int kDof = 2;
  static constexpr int kTask = 2;
  static constexpr int kLin = 8;  // M_x, M_y, F_c,x, F_c,y, F_v,x, F_v,y, b_x, b_y
  static constexpr int kBias = 6;
  static constexpr const char* kName = "motus";
  static constexpr const char* kEffortUnit = "N";
  static constexpr const char* kSpeedUnit = "m/s";
  static constexpr double kDefaultMinSpeed = 0.05;  // m/s

  explicit CartesianStructure(const robots::CartesianBelt&) {}
  double position_scale(int) const noexcept { return 1.0; }
  double effort_scale(int) const noexcept { return 1.0; }
  Matrix<kTask, kDof> jacobian(const Vector<kDof>&) const noexcept { return Matrix<kTask, kDof>::Identity(); }
  Vector<kLin> regressor(int j, const Vector<kDof>&, const Vector<kDof>& qd, const Vector<kDof>& qdd,
                         const Matrix<kTask, kDof>& jac) const noexcept {
    Vector<kLin> phi = Vector<kLin>::Zero();
    phi[j] = qdd[j];
    phi[2 + j] = sign(qd[j]);
    phi[4 + j] = qd[j];
    phi[kBias] = jac(0, j);
    phi[kBias + 1] = jac(1, j);
    return phi;
  }
  static std::array<ParameterInfo, kLin> parameters() {
    return {{{"inertia_x_kg", "kg", 0.0, 1e3, 1.0},
             {"inertia_y_kg", "kg", 0.0, 1e3, 1.0},
             {"coulomb_x_N", "N", 0.0, 1e3, 1.0},
             {"coulomb_y_N", "N", 0.0, 1e3, 1.0},
             {"viscous_x_N_s_per_m", "N·s/m", 0.0, 1e4, 1.0},
             {"viscous_y_N_s_per_m", "N·s/m", 0.0, 1e4, 1.0},
             {"ft_bias_x_N", "N", -1e3, 1e3, 1.0},
             {"ft_bias_y_N", "N", -1e3, 1e3, 1.0}}};
  }
};

/// MIT-MANUS: the coaxial parallelogram five-bar on absolute joint angles (robots::FiveBar).
struct ParallelogramStructure {
  static constexpr int kDof = 2;
  static constexpr int kTask = 2;
  static constexpr int kLin = 10;  // b11, b22, A, S, F_c,1, F_c,2, F_v,1, F_v,2, b_x, b_y
  static constexpr int kBias = 8;
  static constexpr const char* kName = "manus";
  static constexpr const char* kEffortUnit = "N·m";
  static constexpr const char* kSpeedUnit = "rad/s";
  static constexpr double kDefaultMinSpeed = 0.15;  // rad/s
  robots::FiveBar geometry;

  explicit ParallelogramStructure(const robots::FiveBar& m) : geometry(m) {
    if (m.loop != robots::FiveBarLoop::kParallelogram) {
      throw std::invalid_argument("the manus model needs the parallelogram five-bar (robot.five_bar.loop: parallelogram)");
    }
  }
  double position_scale(int) const noexcept { return 1.0; }
  double effort_scale(int) const noexcept { return 1.0; }
  Matrix<kTask, kDof> jacobian(const Vector<kDof>& q) const noexcept { return robots::jacobian(geometry, q); }
  Vector<kLin> regressor(int j, const Vector<kDof>& q, const Vector<kDof>& qd, const Vector<kDof>& qdd,
                         const Matrix<kTask, kDof>& jac) const noexcept {
    const Vector2 theta = q + geometry.proximal_offset;
    const double delta = theta[1] - theta[0];
    const double cd = std::cos(delta), sd = std::sin(delta);
    Vector<kLin> phi = Vector<kLin>::Zero();
    if (j == 0) {  // b11 q̈1 + b12 q̈2 + b12′ θ̇2² + f1
      phi[0] = qdd[0];
      phi[2] = cd * qdd[1] - sd * qd[1] * qd[1];
      phi[3] = sd * qdd[1] + cd * qd[1] * qd[1];
    } else {  // b12 q̈1 + b22 q̈2 − b12′ θ̇1² + f2
      phi[1] = qdd[1];
      phi[2] = cd * qdd[0] + sd * qd[0] * qd[0];
      phi[3] = sd * qdd[0] - cd * qd[0] * qd[0];
    }
    phi[4 + j] = sign(qd[j]);
    phi[6 + j] = qd[j];
    phi[kBias] = jac(0, j);
    phi[kBias + 1] = jac(1, j);
    return phi;
  }
  static std::array<ParameterInfo, kLin> parameters() {
    return {{{"inertia_11_kg_m2", "kg·m²", 0.0, 100.0, 0.1},
             {"inertia_22_kg_m2", "kg·m²", 0.0, 100.0, 0.1},
             {"inertia_12_cos_kg_m2", "kg·m²", -100.0, 100.0, 0.1},
             {"inertia_12_sin_kg_m2", "kg·m²", -100.0, 100.0, 0.1},
             {"coulomb_1_N_m", "N·m", 0.0, 1e3, 0.1},
             {"coulomb_2_N_m", "N·m", 0.0, 1e3, 0.1},
             {"viscous_1_N_m_s_per_rad", "N·m·s/rad", 0.0, 1e3, 0.1},
             {"viscous_2_N_m_s_per_rad", "N·m·s/rad", 0.0, 1e3, 0.1},
             {"ft_bias_x_N", "N", -1e3, 1e3, 1.0},
             {"ft_bias_y_N", "N", -1e3, 1e3, 1.0}}};
  }
};

/// One residual: a sample's equation for one joint, after filtering.
///   r = w·(φᵀθ − k·(T + δ_τ Ṫ) − (G + δ_F Ġ)),  x = (θ, k, δ_τ [ms], δ_F [ms])
template <int Lin, int Dof>
struct Row {
  static constexpr int kFeatures = Lin + 4;  // φ, T, Ṫ, G, Ġ
  Vector<kFeatures> f = Vector<kFeatures>::Zero();
  double weight = 1.0;
  int joint = 0;
  std::size_t sample = 0;  // index on the decimated grid
  Vector<Dof> q = Vector<Dof>::Zero();   // pre-filtered position and velocity at the sample (for the
  Vector<Dof> qd = Vector<Dof>::Zero();  // regressor's sensitivity to the encoder's noise)
};

template <int Lin, int Dof>
struct RowCost {
  static constexpr int kParams = Lin + 3;
  const Row<Lin, Dof>* row;
  template <class T>
  bool operator()(const T* x, T* r) const {
    const auto& f = row->f;
    T model = T(0.0);
    for (int p = 0; p < Lin; ++p) model += x[p] * f[p];
    const T k = x[Lin];
    const T d_tau = x[Lin + 1] * 1e-3;
    const T d_f = x[Lin + 2] * 1e-3;
    const T measured = k * (f[Lin] + d_tau * f[Lin + 1]) + (f[Lin + 2] + d_f * f[Lin + 3]);
    r[0] = row->weight * (model - measured);
    return true;
  }
};

inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

template <class S>
DynamicsFit fit(const S& st, const RunSamples<S::kDof, S::kTask>& run, const DynamicsFitOptions& opt) {
  constexpr int D = S::kDof;
  constexpr int T = S::kTask;
  constexpr int L = S::kLin;
  constexpr int F = L + 4;
  constexpr int P = L + 3;
  using VecQ = Vector<D>;
  using VecX = Vector<T>;
  using VecF = Vector<F>;
  const auto t_start = std::chrono::steady_clock::now();

  const std::size_t n = run.size();
  if (run.motor_torque.size() != n || run.force_world.size() != n) {
    throw std::invalid_argument("RunSamples: positions, torques and forces differ in length");
  }
  if (!(run.period_s > 0.0)) throw std::invalid_argument("RunSamples: the sample period must be positive");
  if (!(opt.cutoff_hz > 0.0) || !(opt.prefilter_hz >= opt.cutoff_hz) || opt.prefilter_hz >= 0.5 / run.period_s) {
    throw std::invalid_argument("cutoff_hz must be > 0 and <= prefilter_hz < half the sample rate");
  }
  const double dt = run.period_s;
  const ZeroPhaseLowPass pre(opt.prefilter_hz, dt);
  const ZeroPhaseLowPass lowpass(opt.cutoff_hz, dt);
  const std::size_t reach = pre.reach_samples() + lowpass.reach_samples();
  const int decim = opt.decimation > 0
                        ? opt.decimation
                        : std::max(1, static_cast<int>(std::floor(1.0 / (dt * 4.0 * opt.cutoff_hz))));
  const double min_speed = opt.min_speed >= 0.0 ? opt.min_speed : S::kDefaultMinSpeed;

  DynamicsFit out;
  out.model = S::kName;
  out.samples_total = n;
  out.decimation = decim;
  out.min_speed = min_speed;
  out.speed_unit = S::kSpeedUnit;
  out.residual_unit = S::kEffortUnit;
  out.cutoff_hz = opt.cutoff_hz;
  out.prefilter_hz = opt.prefilter_hz;
  out.huber_scale = opt.huber_scale;

  // The F/T bias of a free handle: its mean reading (and the standard deviation of that mean).
  VecX bias_mean = VecX::Zero();
  VecX bias_std = VecX::Zero();
  if (opt.free_handle && n > 1) {
    for (const auto& f : run.force_world) bias_mean += f;
    bias_mean /= static_cast<double>(n);
    VecX var = VecX::Zero();
    for (const auto& f : run.force_world) var += (f - bias_mean).cwiseAbs2();
    bias_std = (var / static_cast<double>(n - 1)).cwiseSqrt() / std::sqrt(static_cast<double>(n));
  }

  // Segments.
  std::vector<std::size_t> starts;
  starts.reserve(run.segment_starts.size() + 1);
  starts.push_back(0);
  for (const std::size_t b : run.segment_starts) starts.push_back(b);
  std::sort(starts.begin(), starts.end());
  starts.erase(std::unique(starts.begin(), starts.end()), starts.end());

  std::vector<Row<L, D>> rows;
  std::vector<VecQ> q, tau;
  std::vector<VecX> force;
  std::vector<VecQ> v;
  std::array<std::vector<VecF>, D> feat;
  std::vector<char> fast;
  for (std::size_t s = 0; s < starts.size(); ++s) {
    const std::size_t b = starts[s];
    const std::size_t e = s + 1 < starts.size() ? std::min(starts[s + 1], n) : n;
    if (e <= b || e - b < 2 * reach + 8) continue;
    const std::size_t m = e - b;
    q.assign(m, VecQ::Zero());
    tau.assign(m, VecQ::Zero());
    force.assign(m, VecX::Zero());
    for (std::size_t i = 0; i < m; ++i) {
      for (int j = 0; j < D; ++j) {
        q[i][j] = st.position_scale(j) * run.joint_position[b + i][j];
        tau[i][j] = st.effort_scale(j) * run.motor_torque[b + i][j];
      }
      force[i] = run.force_world[b + i] - bias_mean;
    }
    pre.apply(q, 0, m);
    pre.apply(tau, 0, m);
    pre.apply(force, 0, m);
    v.assign(m, VecQ::Zero());
    for (int j = 0; j < D; ++j) feat[static_cast<std::size_t>(j)].assign(m, VecF::Zero());
    for (std::size_t i = 1; i + 1 < m; ++i) {
      const VecQ qd = (q[i + 1] - q[i - 1]) / (2.0 * dt);
      const VecQ qdd = (q[i + 1] - 2.0 * q[i] + q[i - 1]) / (dt * dt);
      const VecQ taud = (tau[i + 1] - tau[i - 1]) / (2.0 * dt);
      const VecX fd = (force[i + 1] - force[i - 1]) / (2.0 * dt);
      v[i] = qd;
      const Matrix<T, D> jac = st.jacobian(q[i]);
      const VecQ g = jac.transpose() * force[i];
      const VecQ gd = jac.transpose() * fd;
      for (int j = 0; j < D; ++j) {
        VecF& f = feat[static_cast<std::size_t>(j)][i];
        f.template head<L>() = st.regressor(j, q[i], qd, qdd, jac);
        f[L] = tau[i][j];
        f[L + 1] = taud[j];
        f[L + 2] = g[j];
        f[L + 3] = gd[j];
      }
    }
    for (int j = 0; j < D; ++j) {
      auto& fj = feat[static_cast<std::size_t>(j)];
      fj[0] = fj[1];
      fj[m - 1] = fj[m - 2];
      lowpass.apply(fj, 0, m);
    }
    // Usable: fast over ±reach, away from the segment's ends, on the decimation grid.
    for (int j = 0; j < D; ++j) {
      fast.assign(m, 0);
      for (std::size_t i = 1; i + 1 < m; ++i) fast[i] = std::abs(v[i][j]) >= min_speed ? 1 : 0;
      // run length of fast samples ending at i (forward) and starting at i (backward)
      std::vector<std::size_t> ahead(m + 1, 0), behind(m + 1, 0);
      for (std::size_t i = 0; i < m; ++i) behind[i + 1] = fast[i] ? behind[i] + 1 : 0;  // ending at i
      for (std::size_t i = m; i-- > 0;) ahead[i] = fast[i] ? ahead[i + 1] + 1 : 0;      // starting at i
      for (std::size_t i = reach + 1; i + reach + 1 < m; ++i) {
        if ((b + i) % static_cast<std::size_t>(decim) != 0) continue;
        if (behind[i + 1] < reach + 1 || ahead[i] < reach + 1) continue;
        Row<L, D> r;
        r.f = feat[static_cast<std::size_t>(j)][i];
        r.q = q[i];
        r.qd = v[i];
        r.joint = j;
        r.sample = (b + i) / static_cast<std::size_t>(decim);
        rows.push_back(r);
      }
    }
  }
  std::sort(rows.begin(), rows.end(), [](const Row<L, D>& a, const Row<L, D>& c) {
    return a.sample != c.sample ? a.sample < c.sample : a.joint < c.joint;
  });
  out.residuals = rows.size();
  {
    std::size_t used = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) used += (i == 0 || rows[i].sample != rows[i - 1].sample) ? 1 : 0;
    out.samples_used = used;
  }
  if (rows.size() < static_cast<std::size_t>(4 * P)) {
    throw std::runtime_error("too few samples above the speed threshold (" + std::to_string(rows.size()) +
                             " residuals) to identify " + std::to_string(P) + " parameters");
  }

  // Which parameters are free.
  std::array<bool, P> fixed{};
  if (opt.free_handle) {
    fixed[L] = true;      // torque scale
    fixed[L + 2] = true;  // F/T delay
    if constexpr (S::kBias >= 0) {
      for (int a = 0; a < T; ++a) fixed[static_cast<std::size_t>(S::kBias + a)] = true;  // the mean was removed
    }
  }

  // Start: linear least squares with k = 1, δ = 0.
  std::array<double, P> x{};
  {
    std::vector<int> free_lin;
    for (int p = 0; p < L; ++p) {
      if (!fixed[static_cast<std::size_t>(p)]) free_lin.push_back(p);
    }
    Eigen::MatrixXd a(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(free_lin.size()));
    Eigen::VectorXd y(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      for (std::size_t c = 0; c < free_lin.size(); ++c) a(ii, static_cast<Eigen::Index>(c)) = rows[i].f[free_lin[c]];
      y[ii] = rows[i].f[L] + rows[i].f[L + 2];
    }
    const Eigen::VectorXd sol = a.colPivHouseholderQr().solve(y);
    for (std::size_t c = 0; c < free_lin.size(); ++c) x[static_cast<std::size_t>(free_lin[c])] = sol[static_cast<Eigen::Index>(c)];
    x[L] = 1.0;
    const auto info = S::parameters();
    for (int p = 0; p < L; ++p) {
      const auto pu = static_cast<std::size_t>(p);
      x[pu] = std::clamp(x[pu], info[pu].lower, info[pu].upper);
    }
    // Robust σ per joint from the start's residuals.
    std::array<std::vector<double>, D> res;
    for (const auto& r : rows) {
      double mdl = 0.0;
      for (int p = 0; p < L; ++p) mdl += x[static_cast<std::size_t>(p)] * r.f[p];
      res[static_cast<std::size_t>(r.joint)].push_back(mdl - r.f[L] - r.f[L + 2]);
    }
    out.robust_sigma.assign(D, 0.0);
    for (int j = 0; j < D; ++j) {
      auto& rj = res[static_cast<std::size_t>(j)];
      const double med = median(rj);
      for (double& e : rj) e = std::abs(e - med);
      double s = 1.4826 * median(rj);
      if (!(s > 0.0)) s = 1.0;
      out.robust_sigma[static_cast<std::size_t>(j)] = s;
    }
    for (auto& r : rows) r.weight = 1.0 / out.robust_sigma[static_cast<std::size_t>(r.joint)];
  }

  // Ceres; then the inverse Gauss-Newton Hessian A⁻¹ at the solution (ambient: zero rows and
  // columns for fixed entries). A rank-deficient fit makes the covariance fail (null_space_rank 0,
  // the default) instead of giving a pseudo-inverse's small numbers.
  ceres::HuberLoss huber(opt.huber_scale);
  Matrix<P> ainv = Matrix<P>::Zero();
  std::vector<int> constant;
  const auto solve = [&]() {
    constant.clear();
    for (int p = 0; p < P; ++p) {
      if (fixed[static_cast<std::size_t>(p)]) constant.push_back(p);
    }
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    for (const auto& r : rows) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RowCost<L, D>, 1, P>(new RowCost<L, D>{&r}), &huber,
                               x.data());
    }
    const auto info = S::parameters();
    for (int p = 0; p < L; ++p) {
      problem.SetParameterLowerBound(x.data(), p, info[static_cast<std::size_t>(p)].lower);
      problem.SetParameterUpperBound(x.data(), p, info[static_cast<std::size_t>(p)].upper);
    }
    problem.SetParameterLowerBound(x.data(), L, 0.2);  // torque scale
    problem.SetParameterUpperBound(x.data(), L, 5.0);
    for (int p = L + 1; p < P; ++p) {  // delays, ms
      problem.SetParameterLowerBound(x.data(), p, -5.0);
      problem.SetParameterUpperBound(x.data(), p, 5.0);
    }
    if (!constant.empty()) problem.SetManifold(x.data(), new ceres::SubsetManifold(P, constant));
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = opt.max_iterations;
    so.function_tolerance = 1e-12;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    so.logging_type = ceres::SILENT;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    out.iterations += static_cast<int>(summary.iterations.size());
    out.converged = summary.termination_type == ceres::CONVERGENCE;
    out.report = summary.BriefReport();
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    ceres::Covariance covariance(co);
    const std::vector<std::pair<const double*, const double*>> blocks{{x.data(), x.data()}};
    out.covariance_ok = covariance.Compute(blocks, &problem);
    ainv.setZero();
    if (out.covariance_ok) {
      Eigen::Matrix<double, P, P, Eigen::RowMajor> c;
      covariance.GetCovarianceBlock(x.data(), x.data(), c.data());
      ainv = c;
    }
  };
  solve();
  bool scale_unidentifiable = false;
  if (!out.covariance_ok && !fixed[L]) {
    // The F/T sensor saw too little force to set the torque's scale (and to time itself by):
    // fix both and fit again.
    scale_unidentifiable = true;
    fixed[L] = true;
    fixed[L + 2] = true;
    x[L] = 1.0;
    x[L + 2] = 0.0;
    solve();
  }

  // Errors in variables: the encoder's quantization noise (variance Δ²/12, Δ the smallest step in
  // the raw positions) reaches the regressor through the filters and the differences, and biases
  // least squares towards zero by E[NᵀN] (an inertia by var(noise q̈)/var(q̈)). To first order
  //   θ = θ̂ + A⁻¹ Σ_i w_i² Σ_n,i θ̂,   Σ_n,i = Σ_k σ²_q̈,k g_q̈,k g_q̈,kᵀ + σ²_q̇,k g_q̇,k g_q̇,kᵀ
  // with g = ∂φ/∂q̈_k, ∂φ/∂q̇_k at the sample and σ² the noise propagated through the same
  // filters (their impulse responses).
  {
    VecQ quantum = VecQ::Zero();
    for (int j = 0; j < D; ++j) {
      double dmin = std::numeric_limits<double>::infinity();
      for (std::size_t i = 1; i < n; ++i) {
        const double d = std::abs(run.joint_position[i][j] - run.joint_position[i - 1][j]) * std::abs(st.position_scale(j));
        if (d > 0.0 && d < dmin) dmin = d;
      }
      quantum[j] = std::isfinite(dmin) ? dmin : 0.0;
    }
    out.encoder_quantum.assign(quantum.data(), quantum.data() + D);
    // Noise gains of q̈ and q̇ through pre-filter, central difference and regression low-pass.
    const std::size_t len = 8 * reach + 16, mid = len / 2;
    std::vector<Vector<1>> h(len, Vector<1>::Zero());
    h[mid][0] = 1.0;
    pre.apply(h, 0, len);
    std::vector<Vector<1>> ha(len, Vector<1>::Zero()), hv(len, Vector<1>::Zero());
    for (std::size_t i = 1; i + 1 < len; ++i) {
      ha[i][0] = (h[i + 1][0] - 2.0 * h[i][0] + h[i - 1][0]) / (dt * dt);
      hv[i][0] = (h[i + 1][0] - h[i - 1][0]) / (2.0 * dt);
    }
    lowpass.apply(ha, 0, len);
    lowpass.apply(hv, 0, len);
    double gain_a = 0.0, gain_v = 0.0;
    for (std::size_t i = 0; i < len; ++i) {
      gain_a += ha[i][0] * ha[i][0];
      gain_v += hv[i][0] * hv[i][0];
    }
    Matrix<L> noise = Matrix<L>::Zero();  // Σ_i w_i² Σ_n,i over the inliers
    const double a = opt.huber_scale;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      double r = 0.0;
      RowCost<L, D>{&rows[i]}(x.data(), &r);
      if (!(std::abs(r) <= a)) continue;
      const auto& row = rows[i];
      const Vector<L> phi0 = st.regressor(row.joint, row.q, row.qd, VecQ::Zero(), st.jacobian(row.q));
      for (int k = 0; k < D; ++k) {
        const double var_q = quantum[k] * quantum[k] / 12.0;
        if (!(var_q > 0.0)) continue;
        const Matrix<T, D> jac = st.jacobian(row.q);
        const Vector<L> ga = st.regressor(row.joint, row.q, row.qd, VecQ::Unit(k), jac) - phi0;
        const double step = 1e-6 * std::max(1.0, std::abs(row.qd[k]));
        const Vector<L> gv = (st.regressor(row.joint, row.q, VecQ(row.qd + step * VecQ::Unit(k)), VecQ::Zero(), jac) -
                              st.regressor(row.joint, row.q, VecQ(row.qd - step * VecQ::Unit(k)), VecQ::Zero(), jac)) /
                             (2.0 * step);
        const double w2 = row.weight * row.weight;
        noise.noalias() += w2 * var_q * (gain_a * ga * ga.transpose() + gain_v * gv * gv.transpose());
      }
    }
    Vector<P> theta = Vector<P>::Zero();
    for (int p = 0; p < L; ++p) theta[p] = x[static_cast<std::size_t>(p)];
    Vector<P> s_theta = Vector<P>::Zero();
    s_theta.template head<L>() = noise * theta.template head<L>();
    const Vector<P> correction = out.covariance_ok ? Vector<P>(ainv * s_theta) : Vector<P>::Zero();
    const auto info = S::parameters();
    out.quantization_correction.assign(P, 0.0);
    for (int p = 0; p < L; ++p) {
      const auto pu = static_cast<std::size_t>(p);
      if (fixed[pu]) continue;
      const double before = x[pu];
      x[pu] = std::clamp(x[pu] + correction[p], info[pu].lower, info[pu].upper);
      out.quantization_correction[pu] = x[pu] - before;
    }
  }

  // Residuals at the solution (physical units) and the scores for Newey-West.
  std::array<double, P> std_dev{};
  std::vector<double> resid(rows.size());
  {
    std::vector<double> ss(D, 0.0);
    std::vector<std::size_t> cnt(D, 0);
    double all = 0.0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      double r = 0.0;
      RowCost<L, D>{&rows[i]}(x.data(), &r);
      resid[i] = r;  // weighted (in robust σ)
      const double phys = r / rows[i].weight;
      ss[static_cast<std::size_t>(rows[i].joint)] += phys * phys;
      ++cnt[static_cast<std::size_t>(rows[i].joint)];
      all += phys * phys;
    }
    out.residual_rms = std::sqrt(all / static_cast<double>(rows.size()));
    out.residual_rms_joint.resize(D);
    for (int j = 0; j < D; ++j) {
      const auto ju = static_cast<std::size_t>(j);
      out.residual_rms_joint[ju] = cnt[ju] > 0 ? std::sqrt(ss[ju] / static_cast<double>(cnt[ju])) : 0.0;
    }
  }
  if (out.covariance_ok) {
    // Scores g_t = Σ_rows-at-t J_rowᵀ ψ(r_row) (ψ: Huber's influence), grouped by decimated sample.
    const double a = opt.huber_scale;
    std::vector<Vector<P>> scores;
    std::vector<std::size_t> times;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const auto& f = rows[i].f;
      Vector<P> jr = Vector<P>::Zero();  // ∂r/∂x
      for (int p = 0; p < L; ++p) jr[p] = f[p];
      const double d_tau = x[L + 1] * 1e-3;
      jr[L] = -(f[L] + d_tau * f[L + 1]);
      jr[L + 1] = -x[L] * f[L + 1] * 1e-3;
      jr[L + 2] = -f[L + 3] * 1e-3;
      jr *= rows[i].weight;
      for (int p = 0; p < P; ++p) {
        if (fixed[static_cast<std::size_t>(p)]) jr[p] = 0.0;
      }
      const double r = resid[i];
      const double psi = std::abs(r) <= a ? r : a * (r > 0.0 ? 1.0 : -1.0);
      if (times.empty() || times.back() != rows[i].sample) {
        times.push_back(rows[i].sample);
        scores.push_back(Vector<P>::Zero());
      }
      scores.back() += jr * psi;
    }
    const std::size_t nt = scores.size();
    const int lag = std::max(1, static_cast<int>(std::floor(4.0 * std::pow(static_cast<double>(nt) / 100.0, 2.0 / 9.0))));
    out.newey_west_lag = lag;
    Matrix<P> meat = Matrix<P>::Zero();
    for (std::size_t t = 0; t < nt; ++t) {
      meat.noalias() += scores[t] * scores[t].transpose();
      for (std::size_t u = t + 1; u < nt && times[u] - times[t] <= static_cast<std::size_t>(lag); ++u) {
        const double w = 1.0 - static_cast<double>(times[u] - times[t]) / (lag + 1.0);
        meat.noalias() += w * (scores[t] * scores[u].transpose() + scores[u] * scores[t].transpose());
      }
    }
    // Plain: A⁻¹ scaled by the residual variance (for comparison: the widening factor).
    double s2 = 0.0;
    for (double r : resid) s2 += r * r;
    const double dof_resid = static_cast<double>(rows.size()) - static_cast<double>(P - constant.size());
    s2 /= std::max(1.0, dof_resid);
    const Matrix<P> cov = ainv * meat * ainv;
    double widen = 0.0;
    int nfree = 0;
    for (int p = 0; p < P; ++p) {
      const auto pu = static_cast<std::size_t>(p);
      if (fixed[pu]) continue;
      std_dev[pu] = std::sqrt(std::max(0.0, cov(p, p)));
      const double plain = std::sqrt(std::max(0.0, s2 * ainv(p, p)));
      if (plain > 0.0) {
        widen += std_dev[pu] / plain;
        ++nfree;
      }
    }
    out.std_widening = nfree > 0 ? widen / nfree : 1.0;
  } else {
    for (auto& sd : std_dev) sd = std::numeric_limits<double>::quiet_NaN();
  }

  // The report.
  const auto info = S::parameters();
  for (int p = 0; p < L; ++p) {
    const auto pu = static_cast<std::size_t>(p);
    FitParameter fp;
    fp.name = info[pu].name;
    fp.unit = info[pu].unit;
    fp.value = x[pu];
    fp.std = fixed[pu] ? 0.0 : std_dev[pu];
    fp.fixed = fixed[pu];
    fp.quantization_correction = out.quantization_correction[pu];
    if constexpr (S::kBias >= 0) {
      if (opt.free_handle && p >= S::kBias && p < S::kBias + T) {
        fp.value = bias_mean[p - S::kBias];
        fp.std = bias_std[p - S::kBias];
        fp.fixed = false;
        fp.note = "the F/T sensor's mean reading (free handle)";
      }
    }
    out.parameters.push_back(fp);
  }
  if constexpr (S::kBias < 0) {  // vertical: the bias beside the gravity load
    FitParameter fp;
    fp.name = "ft_bias_N";
    fp.unit = "N";
    if (opt.free_handle) {
      fp.value = bias_mean[0];
      fp.std = bias_std[0];
      fp.note = "the F/T sensor's mean reading (free handle)";
    } else {
      fp.fixed = true;
      fp.note = "not identifiable with a hand on the handle: a constant like gravity_N, which includes it";
    }
    out.parameters.push_back(fp);
  }
  {
    FitParameter k;
    k.name = "torque_scale";
    k.unit = "1";
    k.value = x[L];
    k.std = fixed[L] ? 0.0 : std_dev[L];
    k.fixed = fixed[L];
    if (k.fixed && scale_unidentifiable) {
      k.note = "fixed at 1: not identifiable from this log (with it free the fit is singular: the F/T sensor saw "
               "too little force to set the scale); the values are in the units of the drive's torque constant";
    } else if (k.fixed) {
      k.note = "fixed at 1: with a free handle every term scales with the torque constant, so its scale is not "
               "identifiable (the values are in the units of the drive's torque constant)";
    } else {
      k.note = "true torque / measured torque, scaled by the F/T sensor's force";
    }
    out.parameters.push_back(k);
    FitParameter dt_tau;
    dt_tau.name = "torque_delay_s";
    dt_tau.unit = "s";
    dt_tau.value = x[L + 1] * 1e-3;
    dt_tau.std = std_dev[L + 1] * 1e-3;
    dt_tau.note = "the measured torque's timing against the encoders: tau_true(t) = tau_meas(t + delay)";
    out.parameters.push_back(dt_tau);
    FitParameter dt_f;
    dt_f.name = "ft_delay_s";
    dt_f.unit = "s";
    dt_f.value = x[L + 2] * 1e-3;
    dt_f.std = fixed[L + 2] ? 0.0 : std_dev[L + 2] * 1e-3;
    dt_f.fixed = fixed[L + 2];
    dt_f.note = !fixed[L + 2]        ? "the F/T reading's delay: F_true(t) = F_meas(t + delay)"
                : scale_unidentifiable ? "fixed at 0: too little force at the handle to time it by"
                                       : "fixed at 0: no force at a free handle to time it by";
    out.parameters.push_back(dt_f);
  }
  out.fit_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return out;
}

}  // namespace dynamics_detail

/// The vertical module (at the nut: inertia_kg, coulomb_N, viscous_N_s_per_m, gravity_N, ft_bias_N).
inline DynamicsFit fit_dynamics(const robots::ScrewModule& structure, const RunSamples<1, 1>& run,
                                const DynamicsFitOptions& opt = {}) {
  return dynamics_detail::fit(dynamics_detail::VerticalStructure(structure), run, opt);
}
/// CBM-Motus (per belt axis: inertia_x_kg, coulomb_x_N, viscous_x_N_s_per_m, ft_bias_x_N, ...).
inline DynamicsFit fit_dynamics(const robots::CartesianBelt& structure, const RunSamples<2, 2>& run,
                                const DynamicsFitOptions& opt = {}) {
  return dynamics_detail::fit(dynamics_detail::CartesianStructure(structure), run, opt);
}
/// MIT-MANUS (the parallelogram's base inertial parameters, per joint Coulomb and viscous, F/T bias).
inline DynamicsFit fit_dynamics(const robots::FiveBar& structure, const RunSamples<2, 2>& run,
                                const DynamicsFitOptions& opt = {}) {
  return dynamics_detail::fit(dynamics_detail::ParallelogramStructure(structure), run, opt);
}

}  // namespace backdrive::identification
