#pragma once
// Small pieces every interaction law shares: parameter checks that name the
// field and the allowed range (ConfigError), reading Params fields from the
// `controller:` yaml section, a first-order low-pass filter whose coefficient
// follows the measured period, and the task-space inertia of a model.
// Everything used inside update() is noexcept and allocation-free.

#include "backdrive/config/error.hpp"
#include "backdrive/controllers/controller_config.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/types.hpp"

#include <Eigen/LU>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace backdrive::controllers {

namespace detail {

inline std::string range_text(double lo, double hi) {
  std::string s("[");
  s.append(std::to_string(lo)).append(", ").append(std::to_string(hi)).append("]");
  return s;
}

/// Throws ConfigError(law, field, ...) unless lo <= v <= hi (and finite).
inline void check_range(double v, const char* law, const char* field, double lo, double hi) {
  if (!std::isfinite(v) || v < lo || v > hi) {
    std::string problem("= ");
    problem.append(std::to_string(v)).append(" outside the allowed range ").append(range_text(lo, hi));
    throw ConfigError(std::string("controller.").append(law), field, problem);
  }
}

/// Every entry of v in [lo, hi].
template <int N>
inline void check_range_each(const Vector<N>& v, const char* law, const char* field, double lo, double hi) {
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(v[i]) || v[i] < lo || v[i] > hi) {
      std::string problem("entry ");
      problem.append(std::to_string(i)).append(" = ").append(std::to_string(v[i]));
      problem.append(" outside the allowed range ").append(range_text(lo, hi));
      throw ConfigError(std::string("controller.").append(law), field, problem);
    }
  }
}

/// Field `field` of law `law` as an N-vector (scalar broadcast), or `fallback`.
template <int N>
inline Vector<N> read_vector(const ControllerConfig& cfg, const std::string& law, const std::string& field,
                             const Vector<N>& fallback) {
  const std::vector<double> fb(fallback.data(), fallback.data() + N);
  const std::vector<double> v = read_numbers(cfg, law, field, static_cast<std::size_t>(N), fb);
  Vector<N> out;
  for (int i = 0; i < N; ++i) out[i] = v[static_cast<std::size_t>(i)];
  return out;
}

inline double read_scalar(const ControllerConfig& cfg, const std::string& law, const std::string& field,
                          double fallback) {
  return read_numbers(cfg, law, field, 1, {fallback})[0];
}

/// Run validate() and re-throw its error with the file and the full element path.
template <class P>
inline void validate_for_file(const P& p, const ControllerConfig& cfg, const std::string& law) {
  try {
    p.validate();
  } catch (const ConfigError& e) {
    throw ConfigError(cfg.file, "controller." + law + "." + e.element(), e.problem());
  }
}

}  // namespace detail

/// First-order low-pass y' = ω_c (u − y), discretised as
///   y ← y + a (u − y),  a = dt / (dt + 1/(2π f_c)),
/// with dt the measured period (so a late tick filters consistently). A cutoff
/// of 0 means no filtering (y = u).
template <int N>
class LowPass {
 public:
  void set_cutoff(double cutoff_hz) noexcept { cutoff_hz_ = cutoff_hz; }
  double cutoff_hz() const noexcept { return cutoff_hz_; }
  void reset(const Vector<N>& y) noexcept {
    y_ = y;
    primed_ = true;
  }
  void clear() noexcept { primed_ = false; }
  const Vector<N>& value() const noexcept { return y_; }
  const Vector<N>& update(const Vector<N>& u, double dt) noexcept {
    if (!primed_ || !(cutoff_hz_ > 0.0) || !(dt > 0.0)) {
      y_ = u;
      primed_ = true;
      return y_;
    }
    const double tau = 1.0 / (2.0 * std::numbers::pi * cutoff_hz_);
    const double a = dt / (dt + tau);
    y_ += a * (u - y_);
    return y_;
  }

 private:
  double cutoff_hz_ = 0.0;
  Vector<N> y_ = Vector<N>::Zero();
  bool primed_ = false;
};

/// Task-space (operational-space) inertia Λ(q) = (J B⁻¹ Jᵀ)⁻¹ of a model with a
/// square Jacobian, the inertia the hand feels at the handle. Near a
/// singularity the inverse is regularised (ε·I added) so the result stays finite.
template <RobotModel M>
inline Matrix<M::kTaskDim> task_inertia(const M& model, const Vector<M::kDof>& q) noexcept {
  const Matrix<M::kTaskDim, M::kDof> j = jacobian(model, q);
  const Matrix<M::kDof> b = mass_matrix(model, q);
  const Matrix<M::kTaskDim> inv_lambda = j * b.inverse() * j.transpose();
  const double scale = inv_lambda.trace() / M::kTaskDim;
  return (inv_lambda + 1e-9 * (scale > 0.0 ? scale : 1.0) * Matrix<M::kTaskDim>::Identity()).inverse();
}

/// The endpoint force that the joint torques τ exert at the handle,
/// F = (J Jᵀ)⁻¹ J τ (= J⁻ᵀ τ for a square, regular J), regularised near singularities.
template <RobotModel M>
inline Vector<M::kTaskDim> endpoint_force(const M& model, const Vector<M::kDof>& q,
                                          const Vector<M::kDof>& tau) noexcept {
  const Matrix<M::kTaskDim, M::kDof> j = jacobian(model, q);
  const Matrix<M::kTaskDim> jjt = j * j.transpose();
  const double scale = jjt.trace() / M::kTaskDim;
  return (jjt + 1e-12 * (scale > 0.0 ? scale : 1.0) * Matrix<M::kTaskDim>::Identity()).inverse() * (j * tau);
}

}  // namespace backdrive::controllers
