// manus-stiffness: MIT-MANUS under simple (Cartesian) impedance renders
// 2000 N/m stably at 1 kHz (000 §II.B.1: "in excess of 2000 N/m").
//
// Plant: robots/manus.yaml (H1's five-bar model) in the SimDevice: RK4 at
// 10 kHz, 0.5 ms current loop, one tick of command latency, 16-bit encoders,
// the drives' velocity estimate with noise, F/T noise 0.05 N.
// Stiffness: at each of the nine clock points (analysis.clock of manus.yaml)
// the scripted hand (20 kN/m) moves the handle 1 cm along ±x and ±y and holds;
// K = ΔF/Δx from the hand's force and the true handle position while holding.
// Stability: a 1 cm step of the reference with the handle free; after 1 s the
// residual oscillation must be below 0.1 mm.

#include "experiments.hpp"
#include "backdrive/analysis/analysis_config.hpp"
#include "backdrive/analysis/clock_task.hpp"

#include "backdrive/controllers/simple_impedance.hpp"
#include "backdrive/hal/sim/sensors.hpp"
#include "backdrive/robots/load.hpp"


#include <cmath>
#include <cstdio>

namespace backdrive::experiments {

namespace {

using robots::FiveBar;
using Device = hal::sim::SimDevice<FiveBar>;
constexpr double kDt = 0.001;
constexpr double kStiffness = 2000.0;
constexpr double kDamping = 30.0;

// The nine clock points P1..P9 as the robot file's analysis: section places them
// (the same points backdrive-ellipses tabulates).
std::vector<Vector2> clock_points(const std::filesystem::path& yaml) {
  const auto cfg = analysis::load_analysis_config(yaml, FiveBar::kDof);
  const auto points = analysis::clock_points(cfg.clock);
  return {points.begin(), points.end()};
}

hal::sim::SimDeviceParams<2, 2> sim_params(const FiveBar& m, std::uint64_t seed, const Vector2& x_start) {
  hal::sim::SimDeviceParams<2, 2> p;
  p.plant.internal_rate_hz = 10000.0;
  p.plant.current_loop_time_constant_s = 0.0005;
  p.encoder.quantum.setConstant(hal::sim::quantum_from_counts_per_rev(65536.0));
  p.encoder.measure_velocity = true;
  p.encoder.velocity_noise_std.setConstant(0.001);
  p.force_sensor.noise_std_N = 0.05;
  p.latency_ticks = 1;
  p.seed = seed;
  const auto ik = inverse_kinematics(m, x_start);
  if (!ik.ok) throw ConfigError("manus.yaml", "analysis.clock", "a clock point is out of the robot's reach");
  p.initial_state.position = ik.q;
  return p;
}

controllers::CartesianImpedance<FiveBar>::Params impedance() {
  controllers::CartesianImpedance<FiveBar>::Params p;
  p.stiffness.setConstant(kStiffness);
  p.damping.setConstant(kDamping);
  p.gravity_compensation = true;
  return p;
}

}  // namespace

Result run_manus_stiffness(const Options& o) {
  Result r;
  r.experiment = "manus-stiffness";
  const auto yaml = o.robots_dir / "manus.yaml";
  const FiveBar model = robots::load_model<FiveBar>(yaml);
  const std::vector<Vector2> pts = clock_points(yaml);
  const double d = 0.01;
  double worst = kStiffness, worst_dev = 0.0;
  double kmin = 1e9, kmax = -1e9;
  for (std::size_t ip = 0; ip < pts.size(); ++ip) {
    const Vector2 p0 = pts[ip];
    // Waypoints: hold, then for each of +x, −x, +y, −y: out (0.15 s), hold (0.35 s), back (0.15 s).
    hal::sim::ScriptedHand<2>::Params hp;
    hp.stiffness = 20000.0;
    hp.damping = 200.0;
    double t = 0.0;
    hp.waypoints.push_back({t, p0});
    t += 0.1;
    hp.waypoints.push_back({t, p0});
    const Vector2 dirs[4] = {Vector2(d, 0), Vector2(-d, 0), Vector2(0, d), Vector2(0, -d)};
    double hold_end[4];
    for (int k = 0; k < 4; ++k) {
      t += 0.15;
      hp.waypoints.push_back({t, p0 + dirs[k]});
      t += 0.35;
      hp.waypoints.push_back({t, p0 + dirs[k]});
      hold_end[k] = t;
      t += 0.15;
      hp.waypoints.push_back({t, p0});
    }
    auto hand = std::make_unique<hal::sim::ScriptedHand<2>>(hp);
    auto* h = hand.get();
    Device dev(model, sim_params(model, o.seed + ip, p0), std::move(hand));
    controllers::CartesianImpedance<FiveBar> law(model, impedance());
    Vector2 f_sum[4], x_sum[4];
    int cnt[4] = {0, 0, 0, 0};
    for (int k = 0; k < 4; ++k) f_sum[k].setZero(), x_sum[k].setZero();
    run_loop(
        dev, law, model, t, kDt, [&](double, ControlInput<2, 2>& in) { in.x_ref = p0; },
        [&](const TickRecord<2, 2>& rec) {
          for (int k = 0; k < 4; ++k) {
            if (rec.t > hold_end[k] - 0.15 && rec.t <= hold_end[k]) {
              f_sum[k] += h->force_world(rec.t, rec.handle);
              x_sum[k] += rec.handle.position;
              ++cnt[k];
            }
          }
        });
    Vector2 f[4], x[4];
    for (int k = 0; k < 4; ++k) f[k] = f_sum[k] / cnt[k], x[k] = x_sum[k] / cnt[k];
    // The hand's force balances the rendered spring: F_e = K (x − x₀).
    const double kxx = (f[0].x() - f[1].x()) / (x[0].x() - x[1].x());
    const double kyy = (f[2].y() - f[3].y()) / (x[2].y() - x[3].y());
    const double kxy = (f[2].x() - f[3].x()) / (x[2].y() - x[3].y());
    char buf[200];
    std::snprintf(buf, sizeof buf, "P%zu (%.3f, %.3f): K_xx %.1f, K_yy %.1f, K_xy %.1f N/m", ip + 1, p0.x(), p0.y(),
                  kxx, kyy, kxy);
    r.notes.push_back(buf);
    for (double kk : {kxx, kyy}) {
      kmin = std::min(kmin, kk);
      kmax = std::max(kmax, kk);
      if (std::abs(kk - kStiffness) > worst_dev) {
        worst_dev = std::abs(kk - kStiffness);
        worst = kk;
      }
    }
  }
  // Limit cycle after a 1 cm step of the reference, handle free.
  double amp_mm = 0.0;
  {
    const Vector2 p0 = pts[0];
    Device dev(model, sim_params(model, o.seed, p0), nullptr);
    controllers::CartesianImpedance<FiveBar> law(model, impedance());
    Vector2 lo = Vector2::Constant(1e9), hi = Vector2::Constant(-1e9);
    double overshoot = 0.0;
    run_loop(
        dev, law, model, 2.5, kDt,
        [&](double tt, ControlInput<2, 2>& in) { in.x_ref = tt < 0.5 ? p0 : Vector2(p0 + Vector2(d, 0.0)); },
        [&](const TickRecord<2, 2>& rec) {
          overshoot = std::max(overshoot, rec.handle.position.x() - (p0.x() + d));
          if (rec.t >= 1.5) {
            lo = lo.cwiseMin(rec.handle.position);
            hi = hi.cwiseMax(rec.handle.position);
          }
        });
    amp_mm = 1e3 * 0.5 * (hi - lo).maxCoeff();
    char buf[200];
    std::snprintf(buf, sizeof buf, "1 cm step at P1: overshoot %.3f mm; residual oscillation 1-2 s after the step %.5f mm (amplitude)",
                  1e3 * overshoot, amp_mm);
    r.notes.push_back(buf);
  }
  char buf[200];
  std::snprintf(buf, sizeof buf, "rendered stiffness over the nine points and both axes: %.1f .. %.1f N/m", kmin, kmax);
  r.notes.push_back(buf);
  r.checks.push_back(within("stiffness_measured_N_per_m", worst, kStiffness, 0.05 * kStiffness,
                            "000 §II.B.1: 'stiffness in excess of 2000 N/m'; the value farthest from 2000 over the "
                            "nine clock points and both axes; ±5%"));
  r.checks.push_back(at_most("limit_cycle_amplitude_mm", amp_mm, 0.1,
                             "000: stable at 2000 N/m; issue: below 0.1 mm, from 1 s after a 1 cm step"));
  return r;
}

}  // namespace backdrive::experiments
