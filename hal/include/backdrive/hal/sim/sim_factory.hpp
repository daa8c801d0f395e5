#pragma once
// From a parsed `sim:` section to the simulation objects. The dimensions
// (joints, task axes) are known only here, so list lengths, joint indices and
// the environment's parameters are checked here; every error is a
// ConfigError(cfg.file, "sim.<element>", "expected ..."). Outside the loop.
//
// Environment parameters by type (defaults in brackets; docs/sim.md):
//   none
//   wall:          position [0..], normal [1, 0..], stiffness [10000], damping [20]
//   passive_arm:   mass [2], coupling_stiffness [1000], coupling_damping [20],
//                  rest_stiffness [50], rest_damping [5], rest_position [handle at start]
//   patient:       strength_N [30], onset_delay_s [0.2], movement_duration_s [1.5],
//                  drift_m [0], tremor_amplitude_N [0], tremor_frequency_hz [5],
//                  stiffness [400], damping [30], force_noise_std_N [0],
//                  arm_weight_N [0], carried_fraction [1], recovery_per_move [0],
//                  push_N [0], push_delay_s [0.5], push_duration_s [0.2] (a push across the path),
//                  (a weak arm on a handle with a vertical axis: the uncarried weight pulls it down),
//                  recovery: {rate [0], session [1], and the recovered strength_N, onset_delay_s,
//                  movement_duration_s, drift_m, tremor_amplitude_N [each: no change]}
//                  (a parameter p of session n: p + (p_recovered − p)·(1 − (1 − rate)^(n − 1)))
//   scripted_hand: stiffness [20000], damping [200], and either
//                  waypoints: [[t, x..], ...] or sine: {center, amplitude, frequency_hz, phase_rad}

#include "backdrive/config/error.hpp"
#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/hal/sim/sensors.hpp"
#include "backdrive/hal/sim/sim_config.hpp"
#include "backdrive/hal/sim/sim_device.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"

#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace backdrive::hal::sim {

namespace detail {

/// `values` as exactly N numbers (a single number is broadcast); `fallback` when empty.
template <int N>
Vector<N> config_vector(const std::string& file, const std::string& element, const std::vector<double>& values,
                        const Vector<N>& fallback) {
  if (values.empty()) return fallback;
  Vector<N> v;
  if (values.size() == 1) {
    v.setConstant(values[0]);
    return v;
  }
  if (values.size() != static_cast<std::size_t>(N)) {
    throw ConfigError(file, element,
                      "expected " + std::to_string(N) + " numbers, got " + std::to_string(values.size()));
  }
  for (int i = 0; i < N; ++i) v(i) = values[static_cast<std::size_t>(i)];
  return v;
}

class EnvFields {
 public:
  EnvFields(const SimConfig& cfg, std::set<std::string> known) : cfg_(cfg), known_(std::move(known)) {
    for (const auto& kv : cfg_.environment.values) {
      if (known_.count(kv.first) == 0) fail(kv.first, "unknown parameter for type " + cfg_.environment.type + " (known: " + list() + ")");
    }
    if (!cfg_.environment.waypoints.empty() && known_.count("waypoints") == 0) {
      fail("waypoints", "unknown parameter for type " + cfg_.environment.type);
    }
  }
  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw ConfigError(cfg_.file, "sim.environment." + field, problem);
  }
  bool has(const std::string& f) const { return cfg_.environment.values.count(f) != 0; }
  double scalar(const std::string& f, double fallback, double lo, bool lo_open = false) const {
    auto it = cfg_.environment.values.find(f);
    if (it == cfg_.environment.values.end()) return fallback;
    if (it->second.size() != 1) fail(f, "expected one number");
    const double d = it->second[0];
    if (!std::isfinite(d) || (lo_open ? !(d > lo) : !(d >= lo))) {
      fail(f, std::string("expected a finite number ") + (lo_open ? "> " : ">= ") + std::to_string(lo));
    }
    return d;
  }
  template <int N>
  Vector<N> vec(const std::string& f, const Vector<N>& fallback) const {
    auto it = cfg_.environment.values.find(f);
    if (it == cfg_.environment.values.end()) return fallback;
    if (it->second.size() != static_cast<std::size_t>(N)) {
      fail(f, "expected " + std::to_string(N) + " numbers (one per task axis), got " +
                  std::to_string(it->second.size()));
    }
    Vector<N> v;
    for (int i = 0; i < N; ++i) v(i) = it->second[static_cast<std::size_t>(i)];
    return v;
  }

 private:
  std::string list() const {
    std::string s;
    for (const auto& k : known_) s += (s.empty() ? "" : ", ") + k;
    return s;
  }
  const SimConfig& cfg_;
  std::set<std::string> known_;
};

}  // namespace detail

/// Builds the environment `cfg.environment` describes for a TaskDim-axis handle.
template <int TaskDim>
std::unique_ptr<Environment<TaskDim>> make_environment(const SimConfig& cfg) {
  using VecX = Vector<TaskDim>;
  const std::string& type = cfg.environment.type;
  if (type == "none") {
    detail::EnvFields f(cfg, {});
    return std::make_unique<FreeSpace<TaskDim>>();
  }
  if (type == "wall") {
    detail::EnvFields f(cfg, {"position", "normal", "stiffness", "damping"});
    typename SpringDamperWall<TaskDim>::Params p;
    p.position = f.vec<TaskDim>("position", VecX::Zero());
    p.normal = f.vec<TaskDim>("normal", VecX::Unit(0));
    if (!(p.normal.norm() > 0.0)) f.fail("normal", "expected a nonzero vector");
    p.stiffness = f.scalar("stiffness", p.stiffness, 0.0);
    p.damping = f.scalar("damping", p.damping, 0.0);
    return std::make_unique<SpringDamperWall<TaskDim>>(p);
  }
  if (type == "passive_arm") {
    detail::EnvFields f(cfg, {"mass", "coupling_stiffness", "coupling_damping", "rest_stiffness", "rest_damping",
                              "rest_position"});
    typename PassiveArm<TaskDim>::Params p;
    p.mass = f.scalar("mass", p.mass, 0.0, true);
    p.coupling_stiffness = f.scalar("coupling_stiffness", p.coupling_stiffness, 0.0);
    p.coupling_damping = f.scalar("coupling_damping", p.coupling_damping, 0.0);
    p.rest_stiffness = f.scalar("rest_stiffness", p.rest_stiffness, 0.0);
    p.rest_damping = f.scalar("rest_damping", p.rest_damping, 0.0);
    p.has_rest_position = f.has("rest_position");
    p.rest_position = f.vec<TaskDim>("rest_position", VecX::Zero());
    return std::make_unique<PassiveArm<TaskDim>>(p);
  }
  if (type == "patient") {
    detail::EnvFields f(cfg, {"strength_N", "onset_delay_s", "movement_duration_s", "drift_m", "tremor_amplitude_N",
                              "tremor_frequency_hz", "stiffness", "damping", "force_noise_std_N", "arm_weight_N",
                              "carried_fraction", "recovery_per_move", "push_N", "push_delay_s", "push_duration_s",
                              "recovery.rate",
                              "recovery.session", "recovery.strength_N", "recovery.onset_delay_s",
                              "recovery.movement_duration_s", "recovery.drift_m", "recovery.tremor_amplitude_N"});
    typename ActivePatient<TaskDim>::Params p;
    p.strength_N = f.scalar("strength_N", p.strength_N, 0.0);
    p.onset_delay_s = f.scalar("onset_delay_s", p.onset_delay_s, 0.0);
    p.movement_duration_s = f.scalar("movement_duration_s", p.movement_duration_s, 0.0, true);
    p.drift_m = f.scalar("drift_m", p.drift_m, -HUGE_VAL);
    p.tremor_amplitude_N = f.scalar("tremor_amplitude_N", p.tremor_amplitude_N, 0.0);
    p.tremor_frequency_hz = f.scalar("tremor_frequency_hz", p.tremor_frequency_hz, 0.0);
    p.stiffness = f.scalar("stiffness", p.stiffness, 0.0);
    p.damping = f.scalar("damping", p.damping, 0.0);
    p.force_noise_std_N = f.scalar("force_noise_std_N", p.force_noise_std_N, 0.0);
    p.arm_weight_N = f.scalar("arm_weight_N", p.arm_weight_N, 0.0);
    if (p.arm_weight_N > 0.0 && ActivePatient<TaskDim>::kVertical < 0) {
      f.fail("arm_weight_N", "a planar handle moves in a horizontal plane: no vertical axis for the arm's weight");
    }
    p.carried_fraction = f.scalar("carried_fraction", p.carried_fraction, 0.0);
    if (p.carried_fraction > 1.0) f.fail("carried_fraction", "expected a share of the arm's weight in [0, 1]");
    p.recovery_per_move = f.scalar("recovery_per_move", p.recovery_per_move, 0.0);
    if (p.recovery_per_move > 1.0) f.fail("recovery_per_move", "expected a share per move in [0, 1]");
    p.push_N = f.scalar("push_N", p.push_N, 0.0);
    p.push_delay_s = f.scalar("push_delay_s", p.push_delay_s, 0.0);
    p.push_duration_s = f.scalar("push_duration_s", p.push_duration_s, 0.0, true);
    // Recovery from session to session: each parameter moves from its value above
    // (the first session) toward the recovered value by the share
    // r = 1 − (1 − rate)^(session − 1) of the way (rate 0: no recovery).
    const double rate = f.scalar("recovery.rate", 0.0, 0.0);
    if (rate > 1.0) f.fail("recovery.rate", "expected a share per session in [0, 1]");
    const double session = f.scalar("recovery.session", 1.0, 1.0);
    if (session != std::floor(session) || session > 1e6) f.fail("recovery.session", "expected a session number 1, 2, ...");
    const double r = 1.0 - std::pow(1.0 - rate, session - 1.0);
    const auto recover = [&](const char* key, double first, double lo, bool lo_open) {
      const double recovered = f.scalar(std::string("recovery.") + key, first, lo, lo_open);
      return first + (recovered - first) * r;
    };
    p.strength_N = recover("strength_N", p.strength_N, 0.0, false);
    p.onset_delay_s = recover("onset_delay_s", p.onset_delay_s, 0.0, false);
    p.movement_duration_s = recover("movement_duration_s", p.movement_duration_s, 0.0, true);
    p.drift_m = recover("drift_m", p.drift_m, -HUGE_VAL, false);
    p.tremor_amplitude_N = recover("tremor_amplitude_N", p.tremor_amplitude_N, 0.0, false);
    return std::make_unique<ActivePatient<TaskDim>>(p);
  }
  if (type == "scripted_hand") {
    detail::EnvFields f(cfg, {"stiffness", "damping", "waypoints", "sine.center", "sine.amplitude",
                              "sine.frequency_hz", "sine.phase_rad"});
    typename ScriptedHand<TaskDim>::Params p;
    p.stiffness = f.scalar("stiffness", p.stiffness, 0.0, true);
    p.damping = f.scalar("damping", p.damping, 0.0);
    const bool sine = f.has("sine.amplitude") || f.has("sine.center") || f.has("sine.frequency_hz");
    const auto& rows = cfg.environment.waypoints;
    if (sine && !rows.empty()) f.fail("waypoints", "give either waypoints or sine, not both");
    if (!sine && rows.empty()) f.fail("waypoints", "expected waypoints [[t, x..], ...] or a sine {center, amplitude, frequency_hz}");
    if (sine) {
      p.use_sine = true;
      p.sine.center = f.vec<TaskDim>("sine.center", VecX::Zero());
      p.sine.amplitude = f.vec<TaskDim>("sine.amplitude", VecX::Zero());
      p.sine.frequency_hz = f.scalar("sine.frequency_hz", 1.0, 0.0);
      p.sine.phase_rad = f.scalar("sine.phase_rad", 0.0, -HUGE_VAL);
    } else {
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const std::string at = "waypoints[" + std::to_string(i) + "]";
        if (rows[i].size() != static_cast<std::size_t>(TaskDim + 1)) {
          f.fail(at, "expected " + std::to_string(TaskDim + 1) + " numbers [t, x_1.." + std::to_string(TaskDim) +
                         "], got " + std::to_string(rows[i].size()));
        }
        typename ScriptedHand<TaskDim>::Waypoint w;
        w.t = rows[i][0];
        for (int k = 0; k < TaskDim; ++k) w.position(k) = rows[i][static_cast<std::size_t>(k + 1)];
        if (i > 0 && !(w.t > p.waypoints.back().t)) f.fail(at, "expected times strictly increasing");
        p.waypoints.push_back(w);
      }
    }
    return std::make_unique<ScriptedHand<TaskDim>>(std::move(p));
  }
  std::string known;
  for (const auto& t : environment_type_names()) known += (known.empty() ? "" : ", ") + t;
  throw ConfigError(cfg.file, "sim.environment.type", "unknown environment '" + type + "' (known: " + known + ")");
}

/// The device parameters for `model` (the plant's model) from the sim section.
template <RobotModel M>
SimDeviceParams<M::kDof, M::kTaskDim> make_sim_device_params(const SimConfig& cfg, const M& model) {
  constexpr int D = M::kDof;
  constexpr int T = M::kTaskDim;
  using VecQ = Vector<D>;
  SimDeviceParams<D, T> p;
  const std::string& file = cfg.file;
  p.seed = cfg.seed;
  p.latency_ticks = cfg.latency_ticks;
  p.measurement_delay_ticks = cfg.measurement_delay_ticks;

  p.plant.internal_rate_hz = cfg.internal_rate_hz;
  p.plant.current_loop_time_constant_s = cfg.current_loop_time_constant_s;
  p.plant.mass_scale = cfg.plant.mass_scale;
  p.plant.gravity_scale = cfg.plant.gravity_scale;
  p.plant.friction_scale = cfg.plant.friction_scale;
  p.plant.coulomb_velocity_scale = cfg.plant.coulomb_velocity_scale;
  p.plant.extra_viscous = detail::config_vector<D>(file, "sim.plant.extra_viscous", cfg.plant.extra_viscous, VecQ::Zero());
  p.plant.extra_coulomb = detail::config_vector<D>(file, "sim.plant.extra_coulomb", cfg.plant.extra_coulomb, VecQ::Zero());
  p.plant.extra_stribeck = detail::config_vector<D>(file, "sim.plant.stribeck_N", cfg.plant.stribeck, VecQ::Zero());
  p.plant.stribeck_velocity = cfg.plant.stribeck_velocity;
  p.plant.tau_max = detail::config_vector<D>(file, "sim.plant.tau_max", cfg.plant.tau_max, VecQ::Constant(-1.0));
  p.plant.joint_stop_stiffness = detail::config_vector<D>(file, "sim.plant.joint_stop_stiffness",
                                                          cfg.plant.joint_stop_stiffness, VecQ::Zero());
  p.plant.joint_stop_damping = detail::config_vector<D>(file, "sim.plant.joint_stop_damping",
                                                        cfg.plant.joint_stop_damping, VecQ::Zero());

  const VecQ cpr = detail::config_vector<D>(file, "sim.encoder.counts_per_rev", cfg.encoder.counts_per_rev, VecQ::Zero());
  const VecQ cpm = detail::config_vector<D>(file, "sim.encoder.counts_per_metre", cfg.encoder.counts_per_metre, VecQ::Zero());
  for (int i = 0; i < D; ++i) {
    if (cpr(i) > 0.0 && cpm(i) > 0.0) {
      throw ConfigError(file, "sim.encoder", "joint " + std::to_string(i) + " has both counts_per_rev and counts_per_metre");
    }
    p.encoder.quantum(i) = cpr(i) > 0.0 ? quantum_from_counts_per_rev(cpr(i)) : quantum_from_counts_per_metre(cpm(i));
  }
  p.encoder.measure_velocity = cfg.encoder.measure_velocity;
  p.encoder.velocity_noise_std =
      detail::config_vector<D>(file, "sim.encoder.velocity_noise_std", cfg.encoder.velocity_noise_std, VecQ::Zero());

  p.handle_encoder.enabled = cfg.handle_encoder.enabled;
  p.handle_encoder.quantum.setConstant(cfg.handle_encoder.resolution_m);
  p.force_sensor.enabled = cfg.ft_sensor.enabled;
  p.force_sensor.noise_std_N = cfg.ft_sensor.noise_std_N;
  p.force_sensor.bias_N = detail::config_vector<T>(file, "sim.ft_sensor.bias_N", cfg.ft_sensor.bias_N, Vector<T>::Zero());
  p.force_sensor.bandwidth_hz = cfg.ft_sensor.bandwidth_hz;
  p.force_sensor.saturation_N = cfg.ft_sensor.saturation_N;
  p.force_sensor.rotation_world_sensor = yaw_rotation<T>(cfg.ft_sensor.yaw_deg * 3.141592653589793 / 180.0);

  if (!cfg.initial_joint_position.empty()) {
    if (cfg.initial_joint_position.size() != static_cast<std::size_t>(D)) {
      throw ConfigError(file, "sim.initial_joint_position",
                        "expected " + std::to_string(D) + " numbers, got " + std::to_string(cfg.initial_joint_position.size()));
    }
    for (int i = 0; i < D; ++i) p.initial_state.position(i) = cfg.initial_joint_position[static_cast<std::size_t>(i)];
  } else if (!cfg.initial_handle_position.empty()) {
    if (cfg.initial_handle_position.size() != static_cast<std::size_t>(T)) {
      throw ConfigError(file, "sim.initial_handle_position",
                        "expected " + std::to_string(T) + " numbers, got " + std::to_string(cfg.initial_handle_position.size()));
    }
    Vector<T> x;
    for (int i = 0; i < T; ++i) x(i) = cfg.initial_handle_position[static_cast<std::size_t>(i)];
    const auto ik = inverse_kinematics(model, x);
    if (!ik.ok) throw ConfigError(file, "sim.initial_handle_position", "out of reach or singular for this robot");
    p.initial_state.position = ik.q;
  }

  for (std::size_t i = 0; i < cfg.faults.size(); ++i) {
    const FaultEvent& e = cfg.faults[i];
    const bool force_kind = e.kind == FaultKind::kForceSpike || e.kind == FaultKind::kForceNaN;
    const bool joint_kind = e.kind == FaultKind::kEncoderDropout || e.kind == FaultKind::kEncoderStuck ||
                            e.kind == FaultKind::kPositionNaN;
    const int n = force_kind ? T : D;
    if ((force_kind || joint_kind) && e.joint >= n) {
      throw ConfigError(file, "sim.faults[" + std::to_string(i) + "].joint",
                        "expected -1 (all) or an index below " + std::to_string(n) + ", got " + std::to_string(e.joint));
    }
    p.faults.push_back(e);
  }
  return p;
}

/// The whole simulated device: plant from `model`, environment and sensors from `cfg`.
template <RobotModel M>
std::unique_ptr<SimDevice<M>> make_sim_device(const M& model, const SimConfig& cfg) {
  auto params = make_sim_device_params(cfg, model);
  auto env = make_environment<M::kTaskDim>(cfg);
  return std::make_unique<SimDevice<M>>(model, std::move(params), std::move(env));
}

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_HAL_INSTANCES_SIM_FACTORY(EXT, M) EXT template SimDeviceParams<M::kDof, M::kTaskDim> make_sim_device_params<M>(const SimConfig&, const M&); \
  EXT template std::unique_ptr<SimDevice<M>> make_sim_device<M>(const M&, const SimConfig&);
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_HAL_INSTANCES_SIM_FACTORY, extern)

}  // namespace backdrive::hal::sim
