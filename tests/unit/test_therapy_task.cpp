// The clock game's state machine (runtime::ClockTask with the game settings:
// initiation wait, timeout, reach, the last move) and the therapy task
// (runtime::TherapyTask): a hand that leads the wall makes t_m fall, one that
// the wall pushes makes it rise, each game's result reaches the ring and the
// log's events, the session ends after its games, and update() allocates nothing.
#include "backdrive/runtime/tasks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "alloc_counter.hpp"

namespace backdrive {
namespace {

using Input = ControlInput<2, 2>;
using Phase = runtime::ClockMove<2>::Phase;

analysis::ClockSpec game_clock() {
  analysis::ClockSpec c;
  c.centre = Vector3(0.0, 0.5, 0.0);
  c.centre_size = 2;
  c.radius = 0.14;
  c.targets = 8;
  c.move_time_s = 2.0;
  c.dwell_time_s = 0.5;
  c.initiation_speed_fraction = 0.4;
  c.initiation_timeout_s = 1.0;
  c.hit_radius_m = 0.01;
  return c;
}

struct Logged {
  std::vector<TaskEvent> events;
  std::vector<double> times;
};

/// Drives `task` for `seconds` at 1 kHz with a hand the function `hand` moves:
/// hand(t, ref, in) sets in.task (position, velocity) and in.force_world.
template <class Task>
Logged drive(Task& task, double seconds, const std::function<void(double, const TaskReference<2>&, Input&)>& hand,
             TaskReference<2>* last_ref = nullptr) {
  Input in;
  in.task.position = Vector2(0.0, 0.5);
  task.reset(in);
  Logged log;
  TaskReference<2> prev;
  prev.x = in.task.position;
  for (int k = 0; k * 0.001 < seconds; ++k) {
    in.time_s = k * 0.001;
    hand(in.time_s, prev, in);
    TaskReference<2> ref;
    task.update(in, ref);
    for (int i = 0; i < ref.num_events; ++i) {
      log.events.push_back(ref.events[i]);
      log.times.push_back(in.time_s);
    }
    prev = ref;
  }
  if (last_ref != nullptr) *last_ref = prev;
  return log;
}

int count(const Logged& l, TaskEventKind kind) {
  int n = 0;
  for (const auto& e : l.events) n += e.kind == kind ? 1 : 0;
  return n;
}

TEST(ClockGame, TheWallWaitsForTheHandThenStartsAndTheReachIsLogged) {
  runtime::ClockTask<2, 2> task(game_clock());
  // A hand at rest for 0.3 s, then on its own minimum-jerk path to P2 in 1 s.
  const Vector2 p1(0.0, 0.5), p2(0.0, 0.36);
  MinJerkTrajectory<2> path(p1, p2, 0.3, 1.0);
  double wall_at_0_25 = NAN;
  const Logged log = drive(task, 1.2, [&](double t, const TaskReference<2>& prev, Input& in) {
    const auto s = path.sample(t);
    in.task.position = s.position;
    in.task.velocity = s.velocity;
    if (std::abs(t - 0.25) < 1e-9) wall_at_0_25 = (prev.x - p1).norm();
  });
  EXPECT_EQ(wall_at_0_25, 0.0) << "the wall waits at the start while the hand rests";
  ASSERT_EQ(count(log, TaskEventKind::kMoveStart), 1);
  ASSERT_EQ(count(log, TaskEventKind::kInitiation), 1);
  EXPECT_EQ(count(log, TaskEventKind::kTimeout), 0);
  ASSERT_EQ(count(log, TaskEventKind::kReach), 1);
  // Initiation when the hand's speed passes 0.4 · 1.875 · 0.14 / 2 = 0.0525 m/s.
  for (std::size_t i = 0; i < log.events.size(); ++i) {
    if (log.events[i].kind == TaskEventKind::kInitiation) {
      EXPECT_GT(log.events[i].value[2], 0.0525);
      EXPECT_LT(log.events[i].value[2], 0.0525 + 0.01);
      EXPECT_GT(log.times[i], 0.3);
      EXPECT_LT(log.times[i], 0.5);
    }
  }
  EXPECT_TRUE(task.move().initiated);
  EXPECT_TRUE(task.move().reached);
}

TEST(ClockGame, AHandThatNeverMovesGetsTheWallAfterTheTimeout) {
  runtime::ClockTask<2, 2> task(game_clock());
  const Logged log = drive(task, 1.5, [](double, const TaskReference<2>&, Input&) {});
  ASSERT_EQ(count(log, TaskEventKind::kTimeout), 1);
  EXPECT_EQ(count(log, TaskEventKind::kInitiation), 0);
  EXPECT_EQ(task.move().phase, Phase::kMoving);
  EXPECT_NEAR(task.move().wall_start_s, 1.0, 1e-9);
  EXPECT_FALSE(task.move().initiated);
}

TEST(ClockGame, TheLastMoveHoldsItsTargetAndNoMoreArePresented) {
  analysis::ClockSpec c = game_clock();
  c.initiation_speed_fraction = 0.0;  // time-driven: 2.5 s a move
  runtime::ClockTask<2, 2> task(c);
  task.set_max_moves(3);
  TaskReference<2> last;
  const Logged log = drive(task, 10.0, [](double, const TaskReference<2>&, Input&) {}, &last);
  EXPECT_EQ(count(log, TaskEventKind::kMoveStart), 3);
  EXPECT_TRUE(task.stopped());
  EXPECT_EQ(task.moves_done(), 3);
  EXPECT_NEAR((last.x - task.point(2)).norm(), 0.0, 1e-12) << "the third move goes out to P3 and stays";
}

TEST(ClockGame, APatientWhoStartsJustAfterTheTimeoutStillInitiatedIt) {
  analysis::ClockSpec c = game_clock();
  c.initiation_timeout_s = 0.2;
  runtime::ClockTask<2, 2> task(c);
  const Vector2 p1(0.0, 0.5), p2(0.0, 0.36);
  MinJerkTrajectory<2> path(p1, p2, 0.3, 1.0);  // ahead of the 2 s wall once it moves
  const Logged log = drive(task, 1.0, [&](double t, const TaskReference<2>&, Input& in) {
    const auto s = path.sample(t);
    in.task.position = s.position;
    in.task.velocity = s.velocity;
  });
  ASSERT_EQ(count(log, TaskEventKind::kTimeout), 1);
  ASSERT_EQ(count(log, TaskEventKind::kInitiation), 1);
  EXPECT_TRUE(task.move().initiated);
  EXPECT_NEAR(task.move().wall_start_s, 0.2, 1e-9) << "the wall started on the timeout";
}

TEST(ClockGame, AHandPushedByTheWallDidNotInitiate) {
  analysis::ClockSpec c = game_clock();
  c.initiation_timeout_s = 0.2;
  runtime::ClockTask<2, 2> task(c);
  // The hand 1 cm behind the wall, carried at its speed (faster than the threshold mid-move).
  const Logged log = drive(task, 2.0, [](double, const TaskReference<2>& prev, Input& in) {
    if (!prev.move.active) return;
    const Vector2 u = (prev.move.to - prev.move.from).normalized();
    const double x_wall = (prev.x - prev.move.from).dot(u);
    in.task.position = prev.move.from + std::max(0.0, x_wall - 0.01) * u;
    in.task.velocity = prev.xd;
  });
  EXPECT_EQ(count(log, TaskEventKind::kInitiation), 0);
  EXPECT_FALSE(task.move().initiated);
}

runtime::TherapySpec short_session(int games) {
  runtime::TherapySpec s;
  s.games = games;
  s.move_time_s = 3.0;
  s.aim_stiffness = 200.0;
  return s;
}

/// A hand that moves ahead of the wall by `lead` (m) along the axis, with `y` off it.
auto hand_ahead(double lead, double y) {
  return [lead, y](double, const TaskReference<2>& prev, Input& in) {
    if (!prev.move.active) return;
    const Vector2 axis = prev.move.to - prev.move.from;
    const double l = axis.norm();
    const Vector2 u = axis / l;
    const Vector2 n(-u.y(), u.x());
    const double x_wall = (prev.x - prev.move.from).dot(u);
    const double x = std::min(l, x_wall + lead);
    in.task.position = prev.move.from + x * u + y * n;
    in.task.velocity = prev.xd + (lead > 0.0 ? 0.1 : 0.0) * u;  // fast enough to initiate
    in.force_world.setZero();
  };
}

TEST(TherapyTask, AHandAheadOfTheWallShortensTheMoveTimeAndEachGameIsReported) {
  runtime::TherapyTask<2, 2> task(game_clock(), short_session(2));
  const Logged log = drive(task, 400.0, hand_ahead(0.03, 0.0));
  ASSERT_TRUE(task.done());
  runtime::GameReport g;
  std::vector<runtime::GameReport> games;
  while (task.games().try_pop(g)) games.push_back(g);
  ASSERT_EQ(games.size(), 2U);
  EXPECT_EQ(games[0].result.game, 1);
  EXPECT_EQ(games[0].result.moves, 16);
  EXPECT_GT(games[0].result.mean_speed, 0.0);
  EXPECT_LT(games[0].result.t_m_after, 3.0) << "leading the wall: t_m falls";
  EXPECT_LT(games[1].result.t_m_after, games[0].result.t_m_after);
  EXPECT_TRUE(games[1].last);
  EXPECT_EQ(count(log, TaskEventKind::kGameEnd), 2);
  EXPECT_EQ(count(log, TaskEventKind::kSessionEnd), 1);
  EXPECT_EQ(count(log, TaskEventKind::kMoveStart), 32);
  EXPECT_NEAR(task.move_time(), games[1].result.t_m_after, 1e-12);
}

TEST(TherapyTask, AHandTheWallPushesLengthensTheMoveTime) {
  runtime::TherapyTask<2, 2> task(game_clock(), short_session(1));
  // The hand lags 2 cm behind the wall and pushes back on it with 5 N.
  drive(task, 200.0, [](double, const TaskReference<2>& prev, Input& in) {
    if (!prev.move.active) return;
    const Vector2 axis = prev.move.to - prev.move.from;
    const Vector2 u = axis / axis.norm();
    const double x_wall = (prev.x - prev.move.from).dot(u);
    in.task.position = prev.move.from + std::max(0.0, x_wall - 0.02) * u;
    in.task.velocity = prev.xd;
    in.force_world = -5.0 * u;
  });
  ASSERT_TRUE(task.done());
  runtime::GameReport g;
  ASSERT_TRUE(task.games().try_pop(g));
  EXPECT_LT(g.result.mean_speed, 0.0);
  EXPECT_GT(g.result.t_m_after, 3.0) << "pushed by the wall: t_m rises";
}

TEST(TherapyTask, PoorAimRaisesTheAimStiffnessAndTheLawIsToldSo) {
  runtime::TherapyTask<2, 2> task(game_clock(), short_session(1));
  TaskReference<2> last;
  drive(task, 200.0, hand_ahead(0.0, 0.03), &last);
  runtime::GameReport g;
  ASSERT_TRUE(task.games().try_pop(g));
  EXPECT_GT(g.result.k_after, 200.0) << "3 cm off the axis: k rises";
  EXPECT_NEAR(last.move.aim_stiffness, g.result.k_after, 1e-12) << "the law gets the new k";
}

TEST(TherapyTask, UpdateAllocatesNothing) {
  runtime::TherapyTask<2, 2> task(game_clock(), short_session(1));
  Input in;
  in.task.position = Vector2(0.0, 0.5);
  task.reset(in);
  const auto hand = hand_ahead(0.03, 0.005);
  TaskReference<2> prev;
  namespace alloc = backdrive::test::alloc;
  alloc::this_thread = true;
  const long before = alloc::count.load();
  for (int k = 1; k < 60000; ++k) {
    in.time_s = k * 0.001;
    hand(in.time_s, prev, in);
    TaskReference<2> ref;
    task.update(in, ref);
    prev = ref;
  }
  const long during = alloc::count.load() - before;
  alloc::this_thread = false;
  EXPECT_EQ(during, 0);
}

}  // namespace
}  // namespace backdrive
