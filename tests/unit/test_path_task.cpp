// runtime::PathTask (002 Fig. 11): the spline passes through its via points,
// its arc length and curvature are right on a straight line and a circle-like
// arch, the target runs the minimum-jerk time law, the lead shrinks where the
// path curves, the discrete mode presents the via points in turn, and bad
// paths are refused.
#include "backdrive/runtime/path_task.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace backdrive;
using Path = runtime::PathTask<2, 2>;

namespace {

Path::Params arch(bool continuous) {
  Path::Params p;
  p.via = {Vector2(-0.07, 0.0), Vector2(0.0, 0.06), Vector2(0.07, 0.0)};
  p.duration_s = 3.0;
  p.continuous = continuous;
  p.lead_max_m = 0.04;
  p.lead_min_m = 0.01;
  p.curvature_radius_m = 0.1;
  return p;
}

ControlInput<2, 2> at_time(double t) {
  ControlInput<2, 2> in;
  in.time_s = t;
  return in;
}

}  // namespace

TEST(PathTask, AStraightPathHasItsLengthNoCurvatureAndTheLongestLead) {
  Path::Params p = arch(true);
  p.via = {Vector2(0.0, 0.0), Vector2(0.1, 0.0), Vector2(0.3, 0.0)};
  const Path path(p);
  EXPECT_NEAR(path.length(), 0.3, 1e-9);
  for (double s : {0.0, 0.05, 0.15, 0.29}) {
    const auto q = path.at_arc_length(s);
    EXPECT_NEAR(q.position.x(), s, 1e-9);
    EXPECT_NEAR(q.curvature, 0.0, 1e-6);  // (a square root of a cancelling difference)
    EXPECT_NEAR(q.lead, 0.04, 1e-8);
  }
}

TEST(PathTask, TheSplinePassesThroughTheViaPointsAndCurvesAtTheArch) {
  const Path path(arch(true));
  double best = 1.0;
  for (int k = 0; k <= 1000; ++k) {
    const auto q = path.at_arc_length(path.length() * k / 1000.0);
    best = std::min(best, (q.position - Vector2(0.0, 0.06)).norm());
  }
  EXPECT_LT(best, 1e-4);
  EXPECT_NEAR(path.distance_to_path(Vector2(0.0, 0.06)), 0.0, 1e-9);
  const auto top = path.at_arc_length(0.5 * path.length());
  EXPECT_NEAR(path.distance_to_path(top.position + Vector2(0.0, 0.01)), 0.01, 1e-4);  // 1 cm above the top
  // at the top c'(0) = (p2 − p0)/2 = (0.07, 0), c''(0) = 2p0 − 5p1 + 4p2 − p3 = (0, −0.24) with the
  // phantom p3 = 2p2 − p1: κ = 0.07·0.24/0.07³ = 48.98 1/m
  EXPECT_NEAR(top.curvature, 0.24 / (0.07 * 0.07), 0.01 * 0.24 / (0.07 * 0.07)) << "1/m";
  EXPECT_LT(top.lead, 0.5 * (0.04 + 0.01)) << "the lead shrinks where the path curves";
  EXPECT_GT(top.lead, 0.01);
}

TEST(PathTask, TheTargetRunsTheMinimumJerkLawAndPresentsTheEndToThePatient) {
  Path path(arch(true));
  TaskReference<2> ref;
  path.reset(at_time(0.0));
  path.update(at_time(0.0), ref);
  EXPECT_TRUE(ref.target_changed);
  EXPECT_NEAR((ref.target - Vector2(0.07, 0.0)).norm(), 0.0, 1e-12) << "the patient's own target: the end";
  EXPECT_TRUE(ref.move.active && ref.move.moving_target);
  EXPECT_NEAR((ref.move.to - Vector2(-0.07, 0.0)).norm(), 0.0, 1e-9);
  path.update(at_time(1.5), ref);
  EXPECT_FALSE(ref.target_changed);
  EXPECT_NEAR(path.at_time(1.5).arc_length, 0.5 * path.length(), 1e-9);  // τ = ½: s = ½
  EXPECT_NEAR((ref.move.to - path.at_arc_length(0.5 * path.length()).position).norm(), 0.0, 1e-12);
  EXPECT_NEAR(ref.xd.norm(), path.length() * 1.875 / 3.0, 1e-9) << "peak speed 1.875 L/T";
  EXPECT_DOUBLE_EQ(ref.move.lead_distance_m, path.at_time(1.5).lead);
  path.update(at_time(5.0), ref);
  EXPECT_NEAR((ref.move.to - Vector2(0.07, 0.0)).norm(), 0.0, 1e-9);
  EXPECT_EQ(ref.xd.norm(), 0.0);
}

TEST(PathTask, DiscreteModePresentsTheViaPointsInTurn) {
  Path path(arch(false));
  TaskReference<2> ref;
  path.reset(at_time(10.0));
  path.update(at_time(10.0), ref);
  EXPECT_TRUE(ref.target_changed);
  EXPECT_FALSE(ref.move.moving_target);
  EXPECT_NEAR((ref.move.to - Vector2(0.0, 0.06)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(ref.move.move_time_s, 1.5, 1e-12);  // two equal segments share the 3 s
  EXPECT_NEAR(path.switch_time(2), 1.5, 1e-12);
  path.update(at_time(11.499), ref);
  EXPECT_FALSE(ref.target_changed);
  path.update(at_time(11.5), ref);
  EXPECT_TRUE(ref.target_changed);
  EXPECT_NEAR((ref.move.from - Vector2(0.0, 0.06)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((ref.move.to - Vector2(0.07, 0.0)).norm(), 0.0, 1e-12);
  path.update(at_time(20.0), ref);
  EXPECT_FALSE(ref.target_changed);  // the last stays
  EXPECT_NEAR((ref.x - Vector2(0.07, 0.0)).norm(), 0.0, 1e-12);
}

TEST(PathTask, RefusesBadPaths) {
  Path::Params p = arch(true);
  p.via = {Vector2(0.0, 0.0)};
  EXPECT_THROW(Path{p}, ConfigError);
  p = arch(true);
  p.via[1] = p.via[0];
  EXPECT_THROW(Path{p}, ConfigError);
  p = arch(true);
  p.via[2].x() = std::nan("");
  EXPECT_THROW(Path{p}, ConfigError);
  p = arch(true);
  p.lead_min_m = 0.05;  // above lead_max_m
  EXPECT_THROW(Path{p}, ConfigError);
  p = arch(true);
  p.duration_s = 0.0;
  EXPECT_THROW(Path{p}, ConfigError);
}
