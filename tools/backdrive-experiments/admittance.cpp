// admittance-zcl (002 section 2.2.4, Fig. 5, eq. 25-31): the closed-loop
// impedance the hand feels through the low-level admittance structure.
//
// The system as shipped: the CBM-Motus file (robots/motus.yaml: its sensing,
// one tick of command latency, a plant 5 % heavier than the model with 20 %
// more viscous friction and 0.5 N of Coulomb friction the model lacks; the
// loop's estimator; the controller.safety supervisor), the simple impedance
// law as the task-level law (Z_e = B + K/s about the start) on the admittance
// structure (controller.admittance: ʲY_c = 1/(m_c s + b_c), ʲD = k_p + k_i/s,
// Ẑ_r = the model's friction).
//
// A hand drives the handle along x with a sine through a stiff spring (the
// hand is a motion source: 20 kN/m, 200 N·s/m), one frequency per run, the
// velocity amplitude 0.1 m/s at every frequency. Z_cl(jω) = F̂/V̂: the
// Fourier coefficients at ω of the force the hand applies to the handle (the
// plant's environment force) and of the handle's velocity (the plant's state),
// over whole periods after the start-up has settled. That is compared with
//   eq. (30): Z_cl = (D Y_c + 1)⁻¹ (Z_r − Ẑ_r + D (Y_c Z_e + 1))
// for Z_r the PLANT's impedance along x (its mass and viscous friction, its
// Coulomb friction by the describing function 4F_c/(πV) of a sine of velocity
// amplitude V) and Ẑ_r the model's, D, Y_c, Z_e as configured (J = I on the
// Cartesian robot, so joint and task space coincide), and with eq. (31)'s
// limit Z_e + Y_c⁻¹.
// Eq. (30) is continuous-time and knows nothing of the sampled loop: the
// velocity's 50 Hz low-pass, the command latency, the current loop. Its band
// is where those are small against the loop's own dynamics: here 0.5-4 Hz.
//   - zcl_vs_eq30_rel_error: the largest |Z_meas − Z_30|/|Z_30| over the band (≤ 0.15).
//   - zcl_approaches_ze: with Y_c raised ×2 three times (m_c and b_c halved),
//     the RMS over the band of |Z_meas − Z_e|/|Z_e| falls at every step.
//   - zcl_approaches_eq31: with D raised ×2 twice, the RMS error to Z_e + Y_c⁻¹ falls at every step.

#include "experiments.hpp"

#include "backdrive/controllers/admittance.hpp"
#include "backdrive/controllers/simple_impedance.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <numbers>

namespace backdrive::experiments {

namespace {

using robots::CartesianBelt;
using ARig = Rig<CartesianBelt>;
using cplx = std::complex<double>;

constexpr double kStiffness = 100.0;   // K of Z_e [N/m]
constexpr double kDamping = 10.0;      // B of Z_e [N·s/m]
constexpr double kVelocity = 0.1;      // the hand's velocity amplitude [m/s]
constexpr double kHandK = 20000.0, kHandB = 200.0;
constexpr double kBandMax_hz = 4.0;
constexpr double kStiffD = 4.0;      // the Y_c sweep's D: the base's ×4
const std::vector<double> kFrequencies{0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0};

/// One configuration of the structure (per axis; both axes alike).
struct Structure {
  double mass = 1.0, damping = 10.0;     // ʲY_c = 1/(m_c s + b_c)
  double kp = 100.0, ki = 1000.0;        // ʲD = k_p + k_i/s
  Structure scaled_admittance(double f) const { return {mass / f, damping / f, kp, ki}; }
  Structure scaled_gains(double f) const { return {mass, damping, kp * f, ki * f}; }
};

/// The plant's and the model's impedance along x, for eq. (30).
struct Robot {
  double plant_mass = 0.0, plant_viscous = 0.0, plant_coulomb = 0.0;
  double model_viscous = 0.0, model_coulomb = 0.0;
};

Robot robot_terms(const ARig& rig) {
  Robot r;
  const auto& pp = rig.params.plant;
  const auto& fr = rig.model.joint_friction[0];
  r.plant_mass = pp.mass_scale * rig.model.effective_mass()[0];
  r.plant_viscous = pp.friction_scale * fr.viscous + pp.extra_viscous[0];
  r.plant_coulomb = pp.friction_scale * fr.coulomb + pp.extra_coulomb[0];
  r.model_viscous = fr.viscous;
  r.model_coulomb = fr.coulomb;
  return r;
}

cplx z_e(double w) { return kDamping + kStiffness / cplx(0.0, w); }
cplx y_c(const Structure& s, double w) { return 1.0 / (s.mass * cplx(0.0, w) + s.damping); }

/// 002 eq. (30), Coulomb friction by its describing function at velocity amplitude v.
cplx eq30(const Structure& s, const Robot& r, double w, double v) {
  const cplx jw(0.0, w);
  const double df = 4.0 / (std::numbers::pi * v);
  const cplx zr = r.plant_mass * jw + r.plant_viscous + df * r.plant_coulomb;
  const cplx zr_hat = r.model_viscous + df * r.model_coulomb;  // Ẑ_r: friction only (inertia_compensation 0)
  const cplx d = s.kp + s.ki / jw;
  const cplx y = y_c(s, w);
  return (zr - zr_hat + d * (y * z_e(w) + 1.0)) / (d * y + 1.0);
}
/// 002 eq. (31): the limit as D grows.
cplx eq31(const Structure& s, double w) { return z_e(w) + 1.0 / y_c(s, w); }

struct Point {
  double f_hz = 0.0;
  cplx z;             // measured
  double v_amp = 0.0; // the handle's velocity amplitude
};
struct Sweep {
  std::vector<Point> points;
  bool safe_mode = false;
  std::uint32_t faults = 0;
};

std::string list2(double a) {
  const std::string n = config::number_text(a);
  std::string s("[");
  s.append(n).append(", ").append(n).append("]");
  return s;
}

Point measure(ARig& rig, const Structure& s, double f_hz, Sweep& sweep) {
  const double w = 2.0 * std::numbers::pi * f_hz;
  const Vector2 centre = forward_kinematics(rig.model, rig.params.initial_state.position);  // the file's start
  typename MultiSineHand<2>::Component c;
  c.amplitude = Vector2(kVelocity / w, 0.0);
  c.frequency_hz = f_hz;
  const double ramp_s = std::max(0.5, 1.0 / f_hz);
  const double settle_s = ramp_s + std::max(1.0, 2.0 / f_hz);
  const int periods = std::max(2, static_cast<int>(std::ceil(2.0 * f_hz)));
  const double t_end = settle_s + periods / f_hz;
  ARig::Run run;
  run.law = "simple";
  run.set = {{"simple.stiffness", list2(kStiffness)},
             {"simple.damping", list2(kDamping)},
             {"admittance.enabled", "true"},
             {"admittance.mass", list2(s.mass)},
             {"admittance.damping", list2(s.damping)},
             {"admittance.velocity_gain", list2(s.kp)},
             {"admittance.position_gain", list2(s.ki)},
             {"admittance.inertia_compensation", "0"}};
  run.environment = std::make_unique<MultiSineHand<2>>(centre, std::vector{c}, kHandK, kHandB, ramp_s);
  run.seconds = t_end + 0.01;
  cplx fsum = 0.0, vsum = 0.0;
  int n = 0;
  const double dt = 1.0 / rig.file.loop.rate_hz;
  const auto out = rig.run(run, [&](const ARig::View& v, const ARig::Device& d) {
    const double t = v.clock.time_s + dt;  // the plant's time at the tick's end
    if (t < settle_s || t >= t_end - 1e-9) return;
    const cplx e = std::exp(cplx(0.0, -w * t));
    fsum += d.plant().last_force_env_world()[0] * e;  // the hand's force on the handle
    vsum += d.plant().handle().velocity[0] * e;
    ++n;
  });
  sweep.safe_mode = sweep.safe_mode || out.safe_mode;
  sweep.faults |= out.fault_bits;
  Point p;
  p.f_hz = f_hz;
  p.z = std::abs(vsum) > 0.0 ? fsum / vsum : cplx(std::nan(""), 0.0);
  p.v_amp = n > 0 ? 2.0 * std::abs(vsum) / n : 0.0;
  return p;
}

Sweep sweep(ARig& rig, const Structure& s) {
  Sweep sw;
  for (double f : kFrequencies) sw.points.push_back(measure(rig, s, f, sw));
  return sw;
}

/// The largest |Z_meas − Z_30|/|Z_30| over the band.
double worst_eq30(const Sweep& sw, const Structure& s, const Robot& rob) {
  double worst = 0.0;
  for (const auto& p : sw.points) {
    if (p.f_hz > kBandMax_hz) continue;
    const cplx z30 = eq30(s, rob, 2.0 * std::numbers::pi * p.f_hz, p.v_amp);
    const double e = std::abs(p.z - z30) / std::abs(z30);
    worst = std::max(worst, std::isfinite(e) ? e : 1e9);
  }
  return worst;
}

/// RMS over the band of |Z_meas − Z_ref|/|Z_ref|.
template <class Ref>
double rms_rel(const Sweep& sw, Ref&& ref) {
  double s = 0.0;
  int n = 0;
  for (const auto& p : sw.points) {
    if (p.f_hz > kBandMax_hz) continue;
    const cplx zr = ref(p);
    s += std::norm(p.z - zr) / std::norm(zr);
    ++n;
  }
  return n > 0 ? std::sqrt(s / n) : std::nan("");
}

bool strictly_falling(const std::vector<double>& v) {
  for (std::size_t i = 1; i < v.size(); ++i) {
    if (!(v[i] < v[i - 1])) return false;
  }
  return !v.empty();
}

std::string join(const std::vector<double>& v, const char* f) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) s.append(", ");
    s.append(fmt(f, v[i]));
  }
  return s;
}

}  // namespace

Result run_admittance_zcl(const Options& o) {
  Result r;
  r.experiment = "admittance-zcl";
  ARig rig(o.robots_dir / "motus.yaml", o.seed);
  const Robot rob = robot_terms(rig);
  const Structure base;
  r.conditions = rig.conditions();
  json law;
  law["task_law"] = "simple impedance, Z_e = B + K/s: K = " + config::number_text(kStiffness) +
                    " N/m, B = " + config::number_text(kDamping) + " N·s/m";
  law["admittance"] = {{"mass", base.mass}, {"damping", base.damping}, {"velocity_gain", base.kp},
                       {"position_gain", base.ki}, {"compensation", "the model's friction (viscous, Coulomb)"}};
  law["plant_along_x"] = {{"mass_kg", rob.plant_mass}, {"viscous", rob.plant_viscous}, {"coulomb_N", rob.plant_coulomb}};
  law["model_along_x"] = {{"mass_kg", rig.model.effective_mass()[0]}, {"viscous", rob.model_viscous},
                          {"coulomb_N", rob.model_coulomb}};
  r.conditions["structure"] = law;
  r.conditions["hand"] = "a sine along x through 20 kN/m, 200 N·s/m; velocity amplitude 0.1 m/s; one frequency per run";
  r.conditions["frequencies_hz"] = kFrequencies;

  // 1. Eq. (30) at the shipped structure.
  const Sweep s0 = sweep(rig, base);
  const double worst30 = worst_eq30(s0, base, rob);
  std::vector<double> mag, mag30;
  for (const auto& p : s0.points) {
    const double w = 2.0 * std::numbers::pi * p.f_hz;
    const cplx z30 = eq30(base, rob, w, p.v_amp);
    const double e = std::abs(p.z - z30) / std::abs(z30);
    mag.push_back(std::abs(p.z));
    mag30.push_back(std::abs(z30));
    r.notes.push_back(fmt("%.2f Hz: |Z_cl| measured %.2f N·s/m, ", p.f_hz, std::abs(p.z)) +
                      fmt("eq. (30) %.2f (phase %.1f° / ", std::abs(z30), std::arg(p.z) * 180 / std::numbers::pi) +
                      fmt("%.1f°), relative error %.3f", std::arg(z30) * 180 / std::numbers::pi, e));
  }

  {
    // The terms of eq. (30) beyond eq. (31)'s limit: at this D, the limit alone is far off.
    double w31 = 0.0;
    for (const auto& p : s0.points) {
      if (p.f_hz > kBandMax_hz) continue;
      const cplx z = eq31(base, 2.0 * std::numbers::pi * p.f_hz);
      w31 = std::max(w31, std::abs(p.z - z) / std::abs(z));
    }
    r.notes.push_back(fmt("eq. (31) (Z_e + Y_c⁻¹) at this D: worst %.3f over the band", w31));
  }
  // 2. Y_c raised: Z_cl → Z_e (as far as D allows).
  std::vector<double> to_ze, yc30;
  const std::vector<double> yc_scale{0.125, 0.25, 0.5, 1.0};
  bool safe = s0.safe_mode;
  std::uint32_t faults = s0.faults;
  for (double f : yc_scale) {
    const Structure s = base.scaled_gains(kStiffD).scaled_admittance(f);
    const Sweep sw = sweep(rig, s);
    safe = safe || sw.safe_mode;
    faults |= sw.faults;
    to_ze.push_back(rms_rel(sw, [](const Point& p) { return z_e(2.0 * std::numbers::pi * p.f_hz); }));
    yc30.push_back(worst_eq30(sw, s, rob));
  }
  r.notes.push_back("D ×4, Y_c ×1/8, ×1/4, ×1/2, ×1: RMS |Z_cl − Z_e|/|Z_e| over 0.5-4 Hz = " + join(to_ze, "%.3f") +
                    " (eq. 30 within " + join(yc30, "%.3f") + ")");
  {
    // One step further is past the structure's stability limit in contact with the stiff hand
    // (the rendered mass m_c = 0.5 kg, a fifth of the robot's): reported, not checked.
    const Sweep beyond = sweep(rig, base.scaled_gains(kStiffD).scaled_admittance(2.0));
    r.notes.push_back(std::string("D ×4, Y_c ×2 (m_c = 0.5 kg): ") +
                      (beyond.safe_mode ? "unstable against the stiff hand: the supervisor stopped the run"
                                        : fmt("stable, RMS error to Z_e %.3f",
                                              rms_rel(beyond, [](const Point& p) {
                                                return z_e(2.0 * std::numbers::pi * p.f_hz);
                                              }))));
  }

  // 3. D raised: Z_cl → Z_e + Y_c⁻¹ (eq. 31).
  std::vector<double> to_31, d30;
  const std::vector<double> d_scale{1.0, 2.0, 4.0};
  for (double f : d_scale) {
    const Structure s = base.scaled_gains(f);
    const Sweep sw = f == 1.0 ? s0 : sweep(rig, s);
    safe = safe || sw.safe_mode;
    faults |= sw.faults;
    to_31.push_back(rms_rel(sw, [&](const Point& p) { return eq31(s, 2.0 * std::numbers::pi * p.f_hz); }));
    d30.push_back(worst_eq30(sw, s, rob));
  }
  r.notes.push_back("D ×1, ×2, ×4: RMS |Z_cl − (Z_e + Y_c⁻¹)|/|Z_e + Y_c⁻¹| over 0.5-4 Hz = " + join(to_31, "%.3f") +
                    " (eq. 30 within " + join(d30, "%.3f") + ")");

  r.checks.push_back(at_most("zcl_vs_eq30_rel_error", worst30, 0.15,
                             "issue 8: the measured closed-loop impedance against 002 eq. (30), worst over 0.5-4 Hz"));
  r.checks.push_back(at_least("zcl_approaches_ze", strictly_falling(to_ze) ? 1.0 : 0.0, 1.0,
                              "002 eq. (31): the error to Z_e falls at every doubling of Y_c (1 = it does)"));
  r.checks.push_back(at_least("zcl_approaches_eq31", strictly_falling(to_31) ? 1.0 : 0.0, 1.0,
                              "002 eq. (31): the error to Z_e + Y_c⁻¹ falls at every doubling of D (1 = it does)"));
  r.checks.push_back(no_safe_stop(safe ? 1 : 0));
  if (faults != 0) r.notes.push_back(fmt("fault bits seen: 0x%.0f", double(faults)));

  Plot plot;
  plot.title = "admittance-zcl: |Z_cl| measured and by 002 eq. (30)";
  plot.xlabel = "frequency [Hz]";
  plot.ylabel = "|Z_cl| [N·s/m]";
  std::vector<double> fx;
  for (const auto& p : s0.points) fx.push_back(p.f_hz);
  plot.series.push_back({"measured", fx, mag, "#1f77b4", 1.5, ""});
  plot.series.push_back({"eq. (30)", fx, mag30, "#d62728", 1.5, "4 3"});
  r.plot = plot;
  return r;
}

}  // namespace backdrive::experiments
