#pragma once
// backdrive-experiments: shared vocabulary of the reproductions (checks,
// results, plots), the simulated-hand environments, and the rig every
// experiment runs on.
//
// The rig is the shipped system: the robot file's model for the controller,
// its simulated device (the sim: section: encoder, F/T sensor, command
// latency, and a plant whose masses and friction differ from the model), the
// loop's estimator (loop: filters), the safety supervisor of controller.safety
// as the tick's safety stage, and runtime::ControlLoop on the fast clock: the
// same tick backdrive-run runs. An experiment brings only what the paper's
// experiment has: the hand (an Environment), the reference (a TaskStage) and
// the law's parameters (controller overrides). What is measured comes from
// the plant (the handle's true motion, the force the hand applied, the port's
// energy), never from the law's own numbers. Each result states the
// conditions it ran under (JSON `conditions`).

#include "backdrive/controller.hpp"
#include "backdrive/controllers/factory.hpp"
#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/hal/sim/sim_device.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/runtime/tasks.hpp"
#include "backdrive/runtime/system.hpp"

#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace backdrive::experiments {

using json = nlohmann::ordered_json;

/// One comparison of a measured value with the paper's (or the theory's).
struct Check {
  std::string name;
  double measured = 0.0;
  double expected = 0.0;
  double tolerance = 0.0;
  std::string kind;  // "within": |measured − expected| ≤ tolerance; "at_least": measured ≥ expected;
                     // "at_most": measured ≤ expected
  bool pass = false;
  std::string source;  // where the expected value and the tolerance come from
};

inline Check within(std::string name, double measured, double expected, double tolerance, std::string source) {
  Check c{std::move(name), measured, expected, tolerance, "within", false, std::move(source)};
  c.pass = std::isfinite(measured) && std::abs(measured - expected) <= tolerance;
  return c;
}
inline Check at_least(std::string name, double measured, double bound, std::string source) {
  Check c{std::move(name), measured, bound, 0.0, "at_least", false, std::move(source)};
  c.pass = std::isfinite(measured) && measured >= bound;
  return c;
}
inline Check at_most(std::string name, double measured, double bound, std::string source) {
  Check c{std::move(name), measured, bound, 0.0, "at_most", false, std::move(source)};
  c.pass = std::isfinite(measured) && measured <= bound;
  return c;
}
/// The measuring runs of an experiment ran to their end: a figure measured on
/// the supervisor's safe stop is not the law's.
inline Check no_safe_stop(int runs_in_safe_mode) {
  return at_most("safe_mode_runs", runs_in_safe_mode, 0,
                 "the measuring runs end without the safety supervisor's safe stop (a figure measured on a safe "
                 "stop is not the law's); the shipped supervisor is on in every run");
}

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::string color = "#000000";
  double width = 1.5;
  std::string dash;  // SVG stroke-dasharray, empty = solid
};

struct Plot {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
};

struct Result {
  std::string experiment;
  json conditions = json::object();  // what the system ran with (latency, mismatch, sensing, safety)
  std::vector<Check> checks;
  std::vector<std::string> notes;  // measured context, printed before the checks
  std::optional<Plot> plot;
  bool pass() const {
    for (const auto& c : checks) {
      if (!c.pass) return false;
    }
    return !checks.empty();
  }
};

struct Options {
  std::uint64_t seed = 1;
  bool plot = false;
  std::filesystem::path robots_dir;
};

struct Experiment {
  const char* name;
  const char* description;
  Result (*run)(const Options&);
};

const std::vector<Experiment>& registry();

Result run_eq7(const Options&);
Result run_fig3(const Options&);
Result run_colgate(const Options&);
Result run_nac(const Options&);
Result run_manus_stiffness(const Options&);
Result run_manus_backdrive(const Options&);
Result run_channel(const Options&);
Result run_fig5(const Options&);
Result run_mic_passive(const Options&);
Result run_mic_active(const Options&);
Result run_mic_adaptive_stiffness(const Options&);
Result run_weight_support(const Options&);
Result run_mic_perturbed(const Options&);
Result run_admittance_zcl(const Options&);
Result run_moving_target(const Options&);
Result run_mic_pose(const Options&);

void write_svg(const Plot& plot, const std::filesystem::path& file);

std::string fmt(const char* f, double a);
std::string fmt(const char* f, double a, double b);
std::string fmt(const char* f, double a, double b, double c);

// ---------------------------------------------------------------- environments

/// A hand that holds the handle through a stiff spring-damper to a smooth
/// scripted path (a sum of sines about `center`), like hal::sim::ScriptedHand
/// but with several frequencies, so one run excites inertia, friction and stiffness.
template <int TaskDim>
class MultiSineHand final : public hal::sim::Environment<TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  struct Component {
    VecX amplitude = VecX::Zero();
    double frequency_hz = 1.0;
    double phase_rad = 0.0;
  };
  MultiSineHand(VecX center, std::vector<Component> components, double stiffness, double damping,
                double ramp_s = 0.5)
      : center_(center), comps_(std::move(components)), k_(stiffness), b_(damping), ramp_(ramp_s) {}

  TaskState<TaskDim> scripted(double t) const noexcept {
    TaskState<TaskDim> s;
    s.position = center_;
    // Smooth start: the amplitude ramps with a C¹ envelope over ramp_ seconds.
    const double u = ramp_ > 0.0 ? std::min(1.0, t / ramp_) : 1.0;
    const double env = u * u * (3.0 - 2.0 * u);
    const double denv = (ramp_ > 0.0 && t < ramp_) ? 6.0 * u * (1.0 - u) / ramp_ : 0.0;
    for (const auto& c : comps_) {
      const double w = 2.0 * 3.141592653589793 * c.frequency_hz;
      const double sn = std::sin(w * t + c.phase_rad), cs = std::cos(w * t + c.phase_rad);
      s.position += env * c.amplitude * sn;
      s.velocity += c.amplitude * (env * w * cs + denv * sn);
    }
    return s;
  }
  VecX force_world(double t, const TaskState<TaskDim>& h) noexcept override {
    const TaskState<TaskDim> s = scripted(t);
    return k_ * (s.position - h.position) + b_ * (s.velocity - h.velocity);
  }
  bool stateless() const noexcept override { return true; }
  const char* name() const noexcept override { return "multi_sine_hand"; }

 private:
  VecX center_;
  std::vector<Component> comps_;
  double k_, b_, ramp_;
};

/// A stiff half-space wall with a hand pushing the handle into it. Along axis 0
/// the wall occupies dir·(x − surface) > 0 (dir = +1: above the surface, −1:
/// below it, a floor); the push ramps linearly to push_N over ramp_s and then
/// holds, directed into the wall. F = dir·(push − max(0, k·d + b·dir·ẋ)) with d
/// the penetration.
template <int TaskDim>
class PushedWall final : public hal::sim::Environment<TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  PushedWall(double surface, double stiffness, double damping, double push_N, double ramp_s, double dir = 1.0)
      : surface_(surface), k_(stiffness), b_(damping), push_(push_N), ramp_(ramp_s), dir_(dir < 0.0 ? -1.0 : 1.0) {}
  VecX force_world(double t, const TaskState<TaskDim>& h) noexcept override {
    VecX f = VecX::Zero();
    double along = push_ * (ramp_ > 0.0 ? std::min(1.0, t / ramp_) : 1.0);
    const double d = dir_ * (h.position[0] - surface_);
    if (d > 0.0) along -= std::max(0.0, k_ * d + b_ * dir_ * h.velocity[0]);
    f[0] = dir_ * along;
    return f;
  }
  bool stateless() const noexcept override { return true; }
  const char* name() const noexcept override { return "pushed_wall"; }
  double equilibrium() const noexcept { return surface_ + dir_ * push_ / k_; }

 private:
  double surface_, k_, b_, push_, ramp_, dir_;
};

// ---------------------------------------------------------------- the patients

/// The capable patient of `channel` and the `mic-*` experiments: 15 N, reaching in
/// 0.8 s after a 0.1 s onset (the moves' t_m is 2 s), a 1 cm drift off the line,
/// 0.3 N of tremor at 6 Hz, a 300 N/m, 20 N·s/m hand.
template <int N = 2>
typename hal::sim::ActivePatient<N>::Params capable_patient() {
  typename hal::sim::ActivePatient<N>::Params pp;
  pp.strength_N = 15.0;
  pp.onset_delay_s = 0.1;
  pp.movement_duration_s = 0.8;
  pp.drift_m = 0.01;
  pp.tremor_amplitude_N = 0.3;
  pp.tremor_frequency_hz = 6.0;
  pp.stiffness = 300.0;
  pp.damping = 20.0;
  return pp;
}

/// A patient's parameters for a result's `conditions`.
template <int N>
json patient_conditions(const typename hal::sim::ActivePatient<N>::Params& pp) {
  json c;
  c["type"] = "patient";
  c["strength_N"] = pp.strength_N;
  c["onset_delay_s"] = pp.onset_delay_s;
  c["movement_duration_s"] = pp.movement_duration_s;
  c["drift_m"] = pp.drift_m;
  c["tremor_amplitude_N"] = pp.tremor_amplitude_N;
  c["tremor_frequency_hz"] = pp.tremor_frequency_hz;
  c["stiffness"] = pp.stiffness;
  c["damping"] = pp.damping;
  if (pp.arm_weight_N > 0.0) {
    c["arm_weight_N"] = pp.arm_weight_N;
    c["carried_fraction"] = pp.carried_fraction;
    c["recovery_per_move"] = pp.recovery_per_move;
  }
  if (pp.push_N > 0.0) {
    c["push_N"] = pp.push_N;
    c["push_delay_s"] = pp.push_delay_s;
    c["push_duration_s"] = pp.push_duration_s;
  }
  return c;
}
inline json patient_conditions(const hal::sim::ActivePatient<2>::Params& pp) { return patient_conditions<2>(pp); }
inline json patient_conditions(const hal::sim::PassiveArm<2>::Params& arm) {
  json c;
  c["type"] = "passive_arm";
  c["mass"] = arm.mass;
  c["coupling_stiffness"] = arm.coupling_stiffness;
  c["coupling_damping"] = arm.coupling_damping;
  c["rest_stiffness"] = arm.rest_stiffness;
  c["rest_damping"] = arm.rest_damping;
  c["rest_position"] = "where the handle starts (P1)";
  return c;
}

// ---------------------------------------------------------------- the rig

template <RobotModel M, class PlantT = hal::sim::Plant<M>>
class Rig {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  using Device = hal::sim::SimDevice<M, PlantT>;
  using DeviceParams = hal::sim::SimDeviceParams<kDof, kTask>;
  using View = typename runtime::ControlLoop<M>::View;

  /// The robot file's model, sections and device parameters.
  explicit Rig(const std::filesystem::path& yaml, std::uint64_t seed)
      : model(robots::load_model<M>(yaml)), file(runtime::load_robot_file(yaml)) {
    file.sim.seed = seed;
    params = hal::sim::make_sim_device_params(file.sim, model);
  }

  M model;
  runtime::RobotFile file;
  DeviceParams params;
  /// Builds the plant for one run (the default: Plant<M> from the model and params.plant).
  std::function<PlantT(const DeviceParams&)> make_plant;

  /// One run's set-up.
  struct Run {
    std::string law = "simple";
    std::vector<std::pair<std::string, std::string>> set;  // "law.field" = yaml value
    std::unique_ptr<hal::sim::Environment<kTask>> environment;
    TaskStage<kDof, kTask>* task = nullptr;  // null: hold the start
    std::optional<JointState<kDof>> start;   // null: the file's initial state
    double seconds = 1.0;
  };
  struct Outcome {
    runtime::LoopResult result;
    runtime::LoopStatistics stats;
    bool safe_mode = false;
    std::uint32_t fault_bits = 0;
  };

  /// The start state at the handle position x (inverse kinematics).
  JointState<kDof> at(const Vector<kTask>& x) const {
    const auto ik = inverse_kinematics(model, x);
    if (!ik.ok) throw ConfigError(file.path.string(), "(experiment)", "a start point is out of the robot's reach");
    JointState<kDof> s;
    s.position = ik.q;
    return s;
  }

  /// Run through the loop's tick; `on_tick(view, device)` after every tick (the
  /// plant has advanced: the device's plant shows the state at the tick's end).
  template <class OnTick>
  Outcome run(Run& r, OnTick&& on_tick) {
    controllers::ControllerConfig cfg = file.controller;
    for (const auto& [key, value] : r.set) {
      const auto dot = key.find('.');
      cfg.set(key.substr(0, dot), key.substr(dot + 1), value);
    }
    DeviceParams p = params;
    if (r.start) p.initial_state = *r.start;
    std::unique_ptr<Device> dev;
    if constexpr (std::same_as<PlantT, hal::sim::Plant<M>>) {
      if (!make_plant) dev = std::make_unique<Device>(model, p, std::move(r.environment));
    }
    if (!dev) dev = std::make_unique<Device>(make_plant(p), p, std::move(r.environment));
    auto law = controllers::make_controller(r.law, cfg, model, dev->command_latency_ticks());
    auto safety = controllers::make_safety(r.law, cfg, model);
    runtime::LoopOptions lo = file.loop;
    lo.clock = runtime::ClockMode::kFast;
    lo.duration_s = r.seconds;
    lo.ramp_down_s = 0.0;  // the experiment's window ends with the run (no stop ramp inside it)
    lo.handle_signals = false;
    lo.print_warnings = false;
    runtime::ControlLoop<M> loop(model, lo);
    loop.set_safety(safety.get());
    loop.set_task(r.task);
    const Device& d = *dev;
    loop.set_observer([&](const View& v) { on_tick(v, d); });
    Outcome out;
    out.result = loop.run(*dev, *law);
    out.stats = loop.statistics();
    out.safe_mode = safety->safe_mode();
    out.fault_bits = safety->fault_bits();
    return out;
  }

  /// The conditions of this rig's runs, for the JSON (`conditions`).
  json conditions() const {
    json c;
    c["robot_file"] = file.path.filename().string();
    c["latency_ticks"] = params.latency_ticks;
    c["measurement_delay_ticks"] = params.measurement_delay_ticks;
    c["mass_mismatch"] = params.plant.mass_scale - 1.0;
    json fr;
    fr["model"] = "the robot file's friction (robot.friction)";
    fr["plant_scale"] = params.plant.friction_scale;
    fr["extra_viscous"] = config::to_list<kDof>(params.plant.extra_viscous);
    fr["extra_coulomb"] = config::to_list<kDof>(params.plant.extra_coulomb);
    fr["stribeck_peak"] = config::to_list<kDof>(params.plant.extra_stribeck);
    fr["stribeck_velocity"] = params.plant.stribeck_velocity;
    c["friction_mismatch"] = fr;
    json sensing;
    sensing["encoder_quantum"] = config::to_list<kDof>(params.encoder.quantum);
    const std::string lp = file.loop.velocity_cutoff_hz > 0.0 ? ", low-passed" : ", no low-pass";
    sensing["velocity"] = (params.encoder.measure_velocity ? "the drive's" : "encoder backward difference") + lp;
    sensing["handle_encoder"] = params.handle_encoder.enabled;
    if (params.handle_encoder.enabled) sensing["handle_encoder_quantum_m"] = config::to_list<kTask>(params.handle_encoder.quantum);
    sensing["velocity_cutoff_hz"] = file.loop.velocity_cutoff_hz;
    sensing["force_cutoff_hz"] = file.loop.force_cutoff_hz;
    sensing["ft_noise_std_N"] = params.force_sensor.noise_std_N;
    sensing["ft_bandwidth_hz"] = params.force_sensor.bandwidth_hz;
    sensing["ft_bias_N"] = config::to_list<kTask>(params.force_sensor.bias_N);
    sensing["ft_saturation_N"] = params.force_sensor.saturation_N;
    sensing["current_loop_time_constant_s"] = params.plant.current_loop_time_constant_s;
    c["sensing"] = sensing;
    c["safety"] = "the supervisor of controller.safety as the tick's safety stage";
    c["tick"] = "runtime::ControlLoop, fast clock, " + config::number_text(file.loop.rate_hz) + " Hz";
    return c;
  }
};

// ---------------------------------------------------------------- identification

/// Least squares: the apparent 1-DOF impedance the hand feels,
///   F = M·a + F_c·tanh(v/v_s) + G + K·(z − z₀) + B·v,
/// from samples (F, z, v, a).
struct Apparent {
  double mass = 0.0, coulomb = 0.0, gravity = 0.0, stiffness = 0.0, damping = 0.0;
  double rms_residual = 0.0;
  // The force the linear part M·a + G + K(z − z₀) + B·v leaves unexplained,
  // f − (M·a + G + K(z − z₀) + B·v) with the coefficients of the joint fit: the
  // friction as felt, whatever its shape (spikes at reversals included). The
  // tanh column stays in the fit only so that friction is not taken for B.
  double friction_rms = 0.0;   // [N]
  double friction_peak = 0.0;  // max |·| [N]
};

struct ImpedanceSamples {
  std::vector<double> f, z, v, a;
  void add(double f_, double z_, double v_, double a_) {
    f.push_back(f_);
    z.push_back(z_);
    v.push_back(v_);
    a.push_back(a_);
  }
};

inline Apparent fit_apparent(const ImpedanceSamples& s, double z0, double v_smooth) {
  const auto n = static_cast<Eigen::Index>(s.f.size());
  Eigen::MatrixXd a(n, 5);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    a(i, 0) = s.a[k];
    a(i, 1) = std::tanh(s.v[k] / v_smooth);
    a(i, 2) = 1.0;
    a(i, 3) = s.z[k] - z0;
    a(i, 4) = s.v[k];
    b(i) = s.f[k];
  }
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
  Apparent r{c(0), c(1), c(2), c(3), c(4), 0.0};
  r.rms_residual = std::sqrt((a * c - b).squaredNorm() / static_cast<double>(n));
  const Eigen::VectorXd felt = b - (a * c - a.col(1) * c(1));
  r.friction_rms = std::sqrt(felt.squaredNorm() / static_cast<double>(n));
  r.friction_peak = n > 0 ? felt.cwiseAbs().maxCoeff() : 0.0;
  return r;
}

/// Central-difference accelerations of a uniformly sampled velocity.
/// Pearson's correlation of x and y (0 when either is constant or they differ in length).
inline double pearson(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size() || x.empty()) return 0.0;
  const double n = static_cast<double>(x.size());
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i] / n;
    my += y[i] / n;
  }
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxx > 0.0 && syy > 0.0 ? sxy / std::sqrt(sxx * syy) : 0.0;
}

inline std::vector<double> differentiate(const std::vector<double>& v, double dt) {
  std::vector<double> a(v.size(), 0.0);
  for (std::size_t i = 1; i + 1 < v.size(); ++i) a[i] = (v[i + 1] - v[i - 1]) / (2.0 * dt);
  return a;
}

}  // namespace backdrive::experiments
