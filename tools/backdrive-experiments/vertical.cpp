// The vertical-module experiments: eq7 (000 eq. 7), fig3 (000 Fig. 3) and nac
// (Newman's natural admittance controller, 000 [17]).
//
// Plant: robots/vertical.yaml (H1's model: 19 mm lead, ~10 N Coulomb friction at
// the nut, 5.5 kg apparent inertia, gravity on the 3.5 kg carriage) in the
// SimDevice: RK4 at 10 kHz, 0.5 ms current loop, one tick of command latency,
// a 16-bit-per-turn encoder, the drive's velocity estimate with noise, an F/T
// sensor with 0.05 N noise. The loop runs at 1 kHz.
// The hand is a stiff spring-damper (20 kN/m, 200 N·s/m) to a scripted path;
// what it feels (its force and the handle's true motion) is what is measured.

#include "experiments.hpp"

#include "backdrive/controllers/force_feedback_impedance.hpp"
#include "backdrive/controllers/natural_admittance.hpp"
#include "backdrive/controllers/passivity.hpp"
#include "backdrive/controllers/simple_impedance.hpp"
#include "backdrive/hal/sim/sensors.hpp"
#include "backdrive/robots/load.hpp"

#include <cstdio>
#include <memory>

namespace backdrive::experiments {

namespace {

using robots::ScrewModule;
using controllers::CartesianImpedance;
using controllers::ForceFeedbackImpedance;
using controllers::NaturalAdmittance;
using controllers::PassivityLayer;
using controllers::PassivityParams;
using Device = hal::sim::SimDevice<ScrewModule>;

constexpr double kDt = 0.001;         // 1 kHz loop
constexpr double kHandK = 20000.0;    // N/m
constexpr double kHandB = 200.0;      // N·s/m

std::string fmt(const char* f, double a) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}
std::string fmt2(const char* f, double a, double b) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

ScrewModule load_vertical(const Options& o) { return robots::load_model<ScrewModule>(o.robots_dir / "vertical.yaml"); }

double mid_height(const ScrewModule& m) { return 0.5 * (m.workspace_min[0] + m.workspace_max[0]); }

hal::sim::SimDeviceParams<1, 1> sim_params(const ScrewModule& m, std::uint64_t seed, double z_start) {
  hal::sim::SimDeviceParams<1, 1> p;
  p.plant.internal_rate_hz = 10000.0;
  p.plant.current_loop_time_constant_s = 0.0005;
  p.encoder.quantum << hal::sim::quantum_from_counts_per_rev(65536.0);
  p.encoder.measure_velocity = true;
  p.encoder.velocity_noise_std << 0.01;  // rad/s at the motor (≈ 30 µm/s at the nut)
  p.force_sensor.noise_std_N = 0.05;
  p.latency_ticks = 1;
  p.seed = seed;
  p.initial_state.position = inverse_kinematics(m, Vector1(z_start)).q;
  return p;
}

/// The hand of eq7 and nac: two sines (4 cm at 0.6 Hz, 1.2 cm at 2.1 Hz) about z_c,
/// so one run has velocity reversals (friction), accelerations (mass) and
/// displacements (stiffness).
std::unique_ptr<MultiSineHand<1>> identification_hand(double zc) {
  using C = MultiSineHand<1>::Component;
  std::vector<C> comps = {C{Vector1(0.04), 0.6, 0.0}, C{Vector1(0.012), 2.1, 0.7}};
  return std::make_unique<MultiSineHand<1>>(Vector1(zc), comps, kHandK, kHandB);
}

struct HandRun {
  ImpedanceSamples samples;
  std::vector<double> t, z, f;
  double min_energy = 0.0;
};

/// Runs `law` on the vertical module held by `hand` for `seconds`; samples after `skip_s`.
HandRun run_with_hand(const ScrewModule& model, Controller<1, 1>& law, std::unique_ptr<MultiSineHand<1>> hand,
                      double zc, double seconds, double skip_s, std::uint64_t seed) {
  MultiSineHand<1>* h = hand.get();
  Device dev(model, sim_params(model, seed, zc), std::move(hand));
  HandRun r;
  std::vector<double> v;
  run_loop(
      dev, law, model, seconds, kDt,
      [&](double, ControlInput<1, 1>& in) {
        in.x_ref << zc;
        in.xd_ref << 0.0;
      },
      [&](const TickRecord<1, 1>& rec) {
        r.min_energy = std::min(r.min_energy, rec.output.passivity_energy_J);
        if (rec.t <= skip_s) return;
        const double f = h->force_world(rec.t, rec.handle)[0];  // what the hand applies = F_e
        r.t.push_back(rec.t);
        r.z.push_back(rec.handle.position[0]);
        r.f.push_back(f);
        v.push_back(rec.handle.velocity[0]);
      });
  const std::vector<double> a = differentiate(v, kDt);
  for (std::size_t i = 1; i + 1 < v.size(); ++i) r.samples.add(r.f[i], r.z[i], v[i], a[i]);
  return r;
}

CartesianImpedance<ScrewModule>::Params simple_params(double k, double b, bool gravity) {
  CartesianImpedance<ScrewModule>::Params p;
  p.stiffness << k;
  p.damping << b;
  p.gravity_compensation = gravity;
  return p;
}
ForceFeedbackImpedance<ScrewModule>::Params ff_params(double k, double b, double kf, bool gravity) {
  ForceFeedbackImpedance<ScrewModule>::Params p;
  p.stiffness << k;
  p.damping << b;
  p.force_gain = kf;
  p.force_cutoff_hz = 50.0;
  p.gravity_compensation = gravity;
  return p;
}

}  // namespace

// ------------------------------------------------------------------ eq7
Result run_eq7(const Options& o) {
  Result r;
  r.experiment = "eq7";
  const ScrewModule model = load_vertical(o);
  const double zc = mid_height(model);
  const double kf = 5.0, k = 100.0, b = 20.0;
  const double vs = model.nut_friction.smoothing_velocity;
  CartesianImpedance<ScrewModule> simple(model, simple_params(k, b, false));
  ForceFeedbackImpedance<ScrewModule> ff(model, ff_params(k, b, kf, false));
  const HandRun rs = run_with_hand(model, simple, identification_hand(zc), zc, 6.0, 1.0, o.seed);
  const HandRun rf = run_with_hand(model, ff, identification_hand(zc), zc, 6.0, 1.0, o.seed);
  const Apparent as = fit_apparent(rs.samples, zc, vs);
  const Apparent af = fit_apparent(rf.samples, zc, vs);
  r.notes.push_back(fmt2("plant: apparent inertia %.3f kg, gravity %.2f N", model.apparent_mass(),
                         model.moving_mass * model.gravity_accel));
  r.notes.push_back(fmt("plant: Coulomb friction %.2f N at the nut", model.nut_friction.coulomb));
  for (const auto& [label, a] : {std::pair{"simple", as}, std::pair{"force-feedback", af}}) {
    char buf[300];
    std::snprintf(buf, sizeof buf,
                  "%-15s felt: mass %.3f kg, Coulomb %.3f N, gravity %.3f N, K %.2f N/m, B %.2f N·s/m (fit rms %.3f N)",
                  label, a.mass, a.coulomb, a.gravity, a.stiffness, a.damping, a.rms_residual);
    r.notes.push_back(buf);
  }
  const std::string src = "000 eq. (7): simple/force-feedback = 1 + K_f = 6; ";
  r.checks.push_back(within("apparent_mass_ratio", as.mass / af.mass, 1.0 + kf, 0.6,
                            src + "±10%: mass from accelerations at 1 kHz with a 50 Hz force filter and one tick of latency"));
  r.checks.push_back(within("apparent_friction_ratio", as.coulomb / af.coulomb, 1.0 + kf, 0.6,
                            src + "±10%: friction fitted as F_c·tanh(v/v_s) over velocity reversals"));
  r.checks.push_back(within("apparent_gravity_ratio", as.gravity / af.gravity, 1.0 + kf, 0.3,
                            src + "±5%: a static offset, fitted directly"));
  r.checks.push_back(within("stiffness_ratio", af.stiffness / k, 1.0, 0.05,
                            "000 eq. (7): K as commanded (eq. (6) as printed would give K_f/(1+K_f) = 0.83); ±5%"));
  r.checks.push_back(within("damping_ratio", af.damping / b, 1.0, 0.1,
                            "000 eq. (7): B as commanded (printed eq. (6): 0.83); ±10%: the filter and latency add "
                            "a little viscous effect"));
  return r;
}

// ------------------------------------------------------------------ fig3
Result run_fig3(const Options& o) {
  Result r;
  r.experiment = "fig3";
  const ScrewModule model = load_vertical(o);
  const double zc = mid_height(model);
  const double kf = 5.0, k = 100.0, b = 2.0;
  auto slow_hand = [&] {
    using C = MultiSineHand<1>::Component;
    return std::make_unique<MultiSineHand<1>>(Vector1(zc), std::vector<C>{C{Vector1(0.06), 0.25, 0.0}}, kHandK,
                                              kHandB);
  };
  CartesianImpedance<ScrewModule> simple(model, simple_params(k, b, true));
  ForceFeedbackImpedance<ScrewModule> ff(model, ff_params(k, b, kf, true));
  const HandRun rs = run_with_hand(model, simple, slow_hand(), zc, 7.0, 1.0, o.seed);
  const HandRun rf = run_with_hand(model, ff, slow_hand(), zc, 7.0, 1.0, o.seed);
  // Deviation from the ideal spring F = K(z − z₀), and eq. (7)'s prediction of it:
  //   e = M/(1+K_f)·a + F_c/(1+K_f)·tanh(v/v_s) + B·v   (gravity compensated in both laws)
  // shape: rms(e − p)/rms(p), sample by sample, so a law that renders other
  // K, B (e.g. eq. (6) as printed: K·K_f/(1+K_f)) fails even if its rms matches.
  auto rms_err = [&](const HandRun& h, double gain, double* predicted, double* shape, double* diff) {
    double se = 0.0, sp = 0.0, sd = 0.0;
    const std::size_t n = h.samples.f.size();
    for (std::size_t i = 0; i < n; ++i) {
      const double e = h.samples.f[i] - k * (h.samples.z[i] - zc);
      const double p = model.apparent_mass() / (1.0 + gain) * h.samples.a[i] +
                       model.nut_friction.force(h.samples.z[i], h.samples.v[i]) / (1.0 + gain) + b * h.samples.v[i];
      se += e * e;
      sp += p * p;
      sd += (e - p) * (e - p);
    }
    *predicted = std::sqrt(sp / static_cast<double>(n));
    *diff = std::sqrt(sd / static_cast<double>(n));
    *shape = *diff / std::max(*predicted, 1e-12);
    return std::sqrt(se / static_cast<double>(n));
  };
  double pred_s = 0.0, pred_f = 0.0, shape_s = 0.0, shape_f = 0.0, diff_s = 0.0, diff_f = 0.0;
  const double es = rms_err(rs, 0.0, &pred_s, &shape_s, &diff_s);
  const double ef = rms_err(rf, kf, &pred_f, &shape_f, &diff_f);
  r.notes.push_back("100 N/m virtual spring, hand moving ±6 cm at 0.25 Hz; gravity compensated in both laws");
  r.notes.push_back(fmt2("eq. (7) predicts rms deviation %.3f N (simple), %.3f N (force feedback)", pred_s, pred_f));
  {
    char buf[200];
    std::snprintf(buf, sizeof buf, "rms(e - p): %.3f N (simple), %.3f N (force feedback)", diff_s, diff_f);
    r.notes.push_back(buf);
  }
  r.checks.push_back(within("rms_error_simple_N", es, pred_s, 0.15 * pred_s,
                            "000 eq. (7) with K_f = 0 on the plant's inertia and friction along the measured motion; ±15%"));
  r.checks.push_back(within("rms_error_ff_N", ef, pred_f, 0.15 * pred_f,
                            "000 eq. (7) with K_f = 5 along the measured motion; ±15%"));
  r.checks.push_back(at_most("shape_error_simple", shape_s, 0.1,
                             "000 eq. (7), K_f = 0: rms(e − p)/rms(p) sample by sample along the measured motion, e the "
                             "deviation from the ideal spring, p eq. (7)'s prediction; at most 0.1"));
  r.checks.push_back(at_most("shape_error_ff", shape_f, 0.1,
                             "000 eq. (7), K_f = 5: rms(e − p)/rms(p) sample by sample (eq. (6) as printed renders "
                             "K·K_f/(1+K_f) and fails here); at most 0.1"));
  r.checks.push_back(at_least("error_ratio", es / ef, 4.0,
                              "000 Fig. 3: force feedback brings the curve much closer to the ideal spring (issue: at least 4)"));
  if (o.plot) {
    Plot p;
    p.title = "Vertical module rendering a 100 N/m virtual spring (000 Fig. 3)";
    p.xlabel = "displacement z − z₀ [mm]";
    p.ylabel = "force applied by the hand [N]";
    Series s{"simple impedance", {}, {}, "#000000", 1.5, ""};
    Series f{"force-feedback impedance (K_f = 5)", {}, {}, "#888888", 1.5, "6,4"};
    Series i{"ideal 100 N/m", {}, {}, "#000000", 3.0, "10,6"};
    for (std::size_t n = 0; n < rs.z.size(); ++n) {
      s.x.push_back(1e3 * (rs.z[n] - zc));
      s.y.push_back(rs.f[n]);
    }
    for (std::size_t n = 0; n < rf.z.size(); ++n) {
      f.x.push_back(1e3 * (rf.z[n] - zc));
      f.y.push_back(rf.f[n]);
    }
    for (double d = -0.065; d <= 0.0651; d += 0.005) {
      i.x.push_back(1e3 * d);
      i.y.push_back(k * d);
    }
    p.series = {s, f, i};
    r.plot = p;
  }
  return r;
}

// ------------------------------------------------------------------ nac
Result run_nac(const Options& o) {
  Result r;
  r.experiment = "nac";
  const ScrewModule model = load_vertical(o);
  const double zc = mid_height(model);
  const double vs = model.nut_friction.smoothing_velocity;
  NaturalAdmittance<ScrewModule>::Params np;
  np.stiffness << 100.0;
  np.damping << 10.0;
  // High-gain velocity loop (K_v·dt/M ≈ 0.27 at 1 kHz) with a small integral:
  // the integral rejects friction at steady velocity but makes the friction's
  // effective filter Ms²/(Ms² + K_v s + K_i) non-positive-real below √(K_i/M),
  // which against a stiff wall turns friction compensation into an energy
  // source (docs/controllers/natural_admittance.md); K_i = 3000 N/m keeps that
  // corner at 3.7 rad/s.
  np.velocity_gain << 1500.0;
  np.integral_gain << 3000.0;
  np.rolloff_hz = 150.0;
  np.force_cutoff_hz = 0.0;
  np.mass_scale = 1.0;
  auto make_nac = [&] {
    return std::make_unique<PassivityLayer<ScrewModule>>(
        model, std::make_unique<NaturalAdmittance<ScrewModule>>(model, np), PassivityParams{});
  };
  auto nac = make_nac();
  CartesianImpedance<ScrewModule> simple(model, simple_params(100.0, 10.0, true));
  const HandRun rs = run_with_hand(model, simple, identification_hand(zc), zc, 6.0, 1.0, o.seed);
  const HandRun rn = run_with_hand(model, *nac, identification_hand(zc), zc, 6.0, 1.0, o.seed);
  const Apparent as = fit_apparent(rs.samples, zc, vs);
  const Apparent an = fit_apparent(rn.samples, zc, vs);
  for (const auto& [label, a] : {std::pair{"simple", as}, std::pair{"nac", an}}) {
    char buf[300];
    std::snprintf(buf, sizeof buf,
                  "%-7s felt: mass %.3f kg, signed Coulomb term %+.3f N, K %.2f N/m, B %.2f N·s/m (fit rms %.3f N)",
                  label, a.mass, a.coulomb, a.stiffness, a.damping, a.rms_residual);
    r.notes.push_back(buf);
  }
  for (const auto& [label, a] : {std::pair{"simple", as}, std::pair{"nac", an}}) {
    char buf[300];
    std::snprintf(buf, sizeof buf,
                  "%-7s friction felt (hand force less the fitted M, G, K, B part): rms %.3f N, peak %.3f N", label,
                  a.friction_rms, a.friction_peak);
    r.notes.push_back(buf);
  }
  // Passivity: the observer's minimum over free (hand-driven) motion, a passive arm, and the wall.
  const double e_free = rn.min_energy;
  double e_arm = 0.0, e_wall = 0.0;
  {
    hal::sim::PassiveArm<1>::Params ap;
    ap.mass = 2.0;
    ap.coupling_stiffness = 1000.0;
    ap.coupling_damping = 20.0;
    ap.rest_stiffness = 50.0;
    ap.rest_damping = 5.0;
    ap.has_rest_position = true;
    ap.rest_position << zc + 0.05;
    auto law = make_nac();
    Device dev(model, sim_params(model, o.seed, zc), std::make_unique<hal::sim::PassiveArm<1>>(ap));
    run_loop(
        dev, *law, model, 3.0, kDt, [&](double, ControlInput<1, 1>& in) { in.x_ref << zc; },
        [&](const TickRecord<1, 1>& rec) { e_arm = std::min(e_arm, rec.output.passivity_energy_J); });
  }
  {
    auto law = make_nac();
    Device dev(model, sim_params(model, o.seed, zc), std::make_unique<PushedWall<1>>(zc, 20000.0, 0.0, 20.0, 0.2));
    run_loop(
        dev, *law, model, 3.0, kDt, [&](double, ControlInput<1, 1>& in) { in.x_ref << zc; },
        [&](const TickRecord<1, 1>& rec) { e_wall = std::min(e_wall, rec.output.passivity_energy_J); });
  }
  char buf[300];
  std::snprintf(buf, sizeof buf, "observer minimum: free motion %.3g J, passive arm %.3g J, 20 kN/m wall %.3g J", e_free,
                e_arm, e_wall);
  r.notes.push_back(buf);
  const double natural = model.apparent_mass();
  r.checks.push_back(at_least("friction_reduction", as.friction_rms / std::max(an.friction_rms, 1e-9), 5.0,
                              "000 §II.B: NAC 'greatly reduced friction'; issue: at least 5. Measured: rms of the hand "
                              "force left after removing the fitted M·a + G + K·z + B·v [N] (the friction felt, reversal "
                              "spikes included), simple over NAC"));
  r.checks.push_back(within("inertia_ratio", an.mass / natural, 1.0, 0.1,
                            "Newman [17]: NAC keeps the natural inertia (model mass = plant inertia); ±10%"));
  r.checks.push_back(at_least("min_energy_J", std::min({e_free, e_arm, e_wall}), -1e-3,
                              "passivity: the port energy of a passive robot started at rest never goes below 0; "
                              "-1e-3 J allows for sensor noise in the observer"));
  return r;
}

}  // namespace backdrive::experiments
