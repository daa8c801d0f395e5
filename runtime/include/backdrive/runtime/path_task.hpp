#pragma once
// A path task (002 §4, Fig. 11): a movement through via points, presented
// either as a target that moves along a spline through them (continuous: the
// minimal-intervention controller's moving target, the reference sphere of
// radius d_r travelling with it) or as the via points one after the other as
// reaching targets (discrete: the law blends its force at each switch).
//
// The spline is the uniform Catmull-Rom curve through the points (the end
// segments use mirrored phantom points), tabulated by arc length at
// construction. The target's arc length follows a minimum-jerk time law over
// duration_s, s(t) = L·(10τ³ − 15τ⁴ + 6τ⁵) (002: the target "can be
// characterized by any simple principle"; the time slot gives the patient's
// time constraint). The lead distance d_r shrinks where the path curves:
//   d_r = d_min + (d_max − d_min) / (1 + R_c κ)
// with κ the curvature at the target (002: "decreasing the distance when the
// radius of the curvature is small").
//
// In discrete mode segment i (via i → via i+1) is a reaching move with a time
// slot in proportion to its length, presented at the end of the last one.
// The patient's own target (Environment::set_target, through the tick) is the
// path's end in continuous mode, each via point in turn in discrete mode.
// update() is noexcept and allocates nothing (the tables are built once).

#include "backdrive/config/error.hpp"
#include "backdrive/task_stage.hpp"
#include "backdrive/trajectory/min_jerk.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace backdrive::runtime {

template <int Dof, int TaskDim>
class PathTask final : public TaskStage<Dof, TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  using typename TaskStage<Dof, TaskDim>::Input;

  struct Params {
    std::vector<VecX> via;            // the start, the via points, the end (at least 2, consecutive ones apart)
    double duration_s = 4.0;          // the target's time along the whole path [s]
    bool continuous = true;           // true: the moving target (002 Fig. 11); false: the via points in turn
    double lead_max_m = 0.03;         // d_r where the path is straight [m]
    double lead_min_m = 0.005;        // d_r's floor where it curves hard [m]
    double curvature_radius_m = 0.1;  // R_c [m]
    int samples_per_segment = 128;    // the arc-length table's resolution
  };

  explicit PathTask(Params p) : p_(std::move(p)) {
    const std::string where = "(path task)";
    if (p_.via.size() < 2) throw ConfigError(where, "via", "a path needs at least a start and an end");
    for (std::size_t i = 0; i < p_.via.size(); ++i) {
      if (!p_.via[i].allFinite()) throw ConfigError(where, "via", "via point " + std::to_string(i) + " is not finite");
      if (i > 0 && (p_.via[i] - p_.via[i - 1]).norm() < 1e-6) {
        throw ConfigError(where, "via", "via points " + std::to_string(i - 1) + " and " + std::to_string(i) +
                                            " coincide");
      }
    }
    if (!(p_.duration_s > 0.0) || !std::isfinite(p_.duration_s)) {
      throw ConfigError(where, "duration_s", "the path's duration must be > 0");
    }
    if (!(p_.lead_min_m >= 0.0) || !(p_.lead_max_m >= p_.lead_min_m) || !std::isfinite(p_.lead_max_m)) {
      throw ConfigError(where, "lead_max_m", "the lead distances must satisfy 0 <= lead_min_m <= lead_max_m");
    }
    if (!(p_.curvature_radius_m >= 0.0) || p_.samples_per_segment < 2) {
      throw ConfigError(where, "curvature_radius_m", "R_c must be >= 0 and the table at least 2 samples a segment");
    }
    build_table();
    // the discrete mode's time slots: in proportion to the straight segments' lengths
    double total = 0.0;
    for (std::size_t i = 1; i < p_.via.size(); ++i) total += (p_.via[i] - p_.via[i - 1]).norm();
    slot_end_s_.push_back(0.0);
    for (std::size_t i = 1; i < p_.via.size(); ++i) {
      slot_end_s_.push_back(slot_end_s_.back() + p_.duration_s * (p_.via[i] - p_.via[i - 1]).norm() / total);
    }
  }

  void reset(const Input& first) noexcept override {
    t0_ = first.time_s;
    segment_ = -1;
  }

  void update(const Input& in, TaskReference<TaskDim>& ref) noexcept override {
    const double t = in.time_s - t0_;
    ref.target_changed = false;
    ref.move.active = true;
    ref.move.from = p_.via.front();
    ref.move.constrained = false;
    if (p_.continuous) {
      if (segment_ < 0) {  // the patient's own target: the end
        segment_ = 0;
        present(ref, p_.via.back(), static_cast<int>(p_.via.size()));
      }
      const Sample s = at_time(t);
      ref.x = s.position;
      ref.xd = s.velocity;
      ref.move.to = s.position;
      ref.move.move_time_s = p_.duration_s;
      ref.move.moving_target = true;
      ref.move.lead_distance_m = s.lead;
      return;
    }
    // discrete: via point i+1 from the end of slot i
    int seg = 0;
    while (seg + 2 < static_cast<int>(p_.via.size()) && t >= slot_end_s_[static_cast<std::size_t>(seg) + 1]) ++seg;
    const auto i = static_cast<std::size_t>(seg);
    if (seg != segment_) {
      segment_ = seg;
      present(ref, p_.via[i + 1], seg + 2);
    }
    ref.move.from = p_.via[i];
    ref.move.to = p_.via[i + 1];
    ref.move.move_time_s = slot_end_s_[i + 1] - slot_end_s_[i];
    ref.move.moving_target = false;
    ref.move.lead_distance_m = std::numeric_limits<double>::quiet_NaN();
    const MinJerkTrajectory<TaskDim> seg_traj(p_.via[i], p_.via[i + 1], slot_end_s_[i], ref.move.move_time_s);
    const auto m = seg_traj.sample(t);
    ref.x = m.position;
    ref.xd = m.velocity;
  }
  const char* name() const noexcept override { return "path"; }

  struct Sample {
    VecX position = VecX::Zero();
    VecX velocity = VecX::Zero();
    double arc_length = 0.0;  // [m]
    double curvature = 0.0;   // κ [1/m]
    double lead = 0.0;        // d_r [m]
  };

  /// The target at task time t (continuous mode's; t ≥ duration: the end).
  Sample at_time(double t) const noexcept {
    const double length = arc_.back();
    const MinJerkProfile mj = min_jerk_profile(t / p_.duration_s);
    Sample s = at_arc_length(length * mj.s);
    const double speed = t > 0.0 && t < p_.duration_s ? length * mj.ds / p_.duration_s : 0.0;
    s.velocity = s.velocity * speed;  // (at_arc_length gives the unit tangent)
    return s;
  }

  /// The point at arc length `s` from the start (clamped to the path), its unit tangent as `velocity`.
  Sample at_arc_length(double s) const noexcept {
    Sample out;
    const double length = arc_.back();
    s = std::clamp(std::isfinite(s) ? s : 0.0, 0.0, length);
    const auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
    std::size_t k = it == arc_.end() ? arc_.size() - 1 : static_cast<std::size_t>(it - arc_.begin());
    if (k == 0) k = 1;
    const double span = arc_[k] - arc_[k - 1];
    const double u = span > 0.0 ? (s - arc_[k - 1]) / span : 0.0;
    out.position = points_[k - 1] + u * (points_[k] - points_[k - 1]);
    const VecX d = points_[k] - points_[k - 1];
    const double dn = d.norm();
    out.velocity = dn > 0.0 ? VecX(d / dn) : VecX::Zero();
    out.arc_length = s;
    out.curvature = curvature_[k - 1] + u * (curvature_[k] - curvature_[k - 1]);
    out.lead = lead_for(out.curvature);
    return out;
  }

  /// d_r for curvature κ.
  double lead_for(double curvature) const noexcept {
    return p_.lead_min_m + (p_.lead_max_m - p_.lead_min_m) / (1.0 + p_.curvature_radius_m * std::fabs(curvature));
  }

  /// The distance from x to the path (the tabulated polyline; not for the real-time thread's hot path).
  double distance_to_path(const VecX& x) const noexcept {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 1; k < points_.size(); ++k) {
      const VecX a = points_[k - 1], d = points_[k] - a;
      const double dd = d.squaredNorm();
      const double u = dd > 0.0 ? std::clamp((x - a).dot(d) / dd, 0.0, 1.0) : 0.0;
      best = std::min(best, (x - (a + u * d)).norm());
    }
    return best;
  }

  double length() const noexcept { return arc_.back(); }
  /// The task time at which via point i (1 ≤ i) is presented in discrete mode (its slot's start).
  double switch_time(std::size_t i) const noexcept {
    if (i == 0) return 0.0;
    return slot_end_s_[std::min(i - 1, slot_end_s_.size() - 1)];
  }
  const Params& params() const noexcept { return p_; }

 private:
  void present(TaskReference<TaskDim>& ref, const VecX& target, int number) noexcept {
    ref.target_changed = true;
    ref.target = target;
    ref.target_point = number;
    char text[32];
    std::snprintf(text, sizeof text, "via %d", number);
    ref.add_event(TaskEventKind::kMoveStart, number, number - 1, 0.0, text);
  }

  /// Catmull-Rom (uniform) segment i of the via list at u ∈ [0, 1], and its first and second derivatives in u.
  void catmull_rom(std::size_t i, double u, VecX& c, VecX& d1, VecX& d2) const {
    const auto& v = p_.via;
    const std::size_t n = v.size();
    const VecX p1 = v[i], p2 = v[i + 1];
    const VecX p0 = i > 0 ? v[i - 1] : VecX(2.0 * p1 - p2);
    const VecX p3 = i + 2 < n ? v[i + 2] : VecX(2.0 * p2 - p1);
    const VecX a = 2.0 * p1, b = p2 - p0, cc = 2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3, dd = -p0 + 3.0 * p1 - 3.0 * p2 + p3;
    c = 0.5 * (a + b * u + cc * u * u + dd * u * u * u);
    d1 = 0.5 * (b + 2.0 * cc * u + 3.0 * dd * u * u);
    d2 = 0.5 * (2.0 * cc + 6.0 * dd * u);
  }

  void build_table() {
    const int m = p_.samples_per_segment;
    for (std::size_t i = 0; i + 1 < p_.via.size(); ++i) {
      for (int k = (i == 0 ? 0 : 1); k <= m; ++k) {
        VecX c, d1, d2;
        catmull_rom(i, static_cast<double>(k) / m, c, d1, d2);
        const double n1 = d1.norm();
        const double cross2 = d1.squaredNorm() * d2.squaredNorm() - d1.dot(d2) * d1.dot(d2);
        const double kappa = n1 > 1e-12 ? std::sqrt(std::max(0.0, cross2)) / (n1 * n1 * n1) : 0.0;
        if (!points_.empty()) arc_.push_back(arc_.back() + (c - points_.back()).norm());
        else arc_.push_back(0.0);
        points_.push_back(c);
        curvature_.push_back(kappa);
      }
    }
  }

  Params p_;
  std::vector<VecX> points_;
  std::vector<double> arc_;
  std::vector<double> curvature_;
  std::vector<double> slot_end_s_;
  double t0_ = 0.0;
  int segment_ = -1;
};

}  // namespace backdrive::runtime
