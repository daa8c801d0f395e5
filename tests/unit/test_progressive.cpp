// The performance-based progressive algorithm (000 section III; Krebs et al. 2003):
// each rule's direction in isolation, the α table, the update schedule, the
// bounds, NaN safety and a small game checked against hand computation.

#include "backdrive/analysis/progressive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <limits>

using backdrive::ConfigError;
using backdrive::analysis::GameResult;
using backdrive::analysis::kMaxMovesPerGame;
using backdrive::analysis::MoveMetrics;
using backdrive::analysis::MoveSample;
using backdrive::analysis::MoveScores;
using backdrive::analysis::ProgressiveAlgorithm;
using backdrive::analysis::ProgressiveParams;
using backdrive::analysis::progressive_level;

namespace {

constexpr double kLm = 0.1;   // m, the move length of 000 Fig. 4
constexpr double kK = 200.0;  // N/m, aim stiffness during the moves
constexpr double kTol = 1e-12;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// rms(y) at which the raw deviation score 2.65·rms − 8e-5·k is ~0 for k = 200:
// 8e-5·200/2.65 = 0.0060377 m. Gives a deviation score inside the dead band.
constexpr double kNeutralY = 0.0060377;

// A move of n samples at 1 kHz with constant offsets: x − x_wall = lead (may be
// negative: behind the wall), v_x·f_x = power, |y| = y.
MoveScores steady_move(double lead, double power, double y, double k = kK, int n = 1000) {
  MoveMetrics mm;
  mm.begin(kLm);
  for (int i = 0; i < n; ++i) {
    const double wall = kLm * (i + 1) / n;
    MoveSample s;
    s.dt = 1e-3;
    s.x_wall = wall;
    s.x = wall + lead;
    s.y = (i % 2 == 0) ? y : -y;
    s.v_x = 0.1;
    s.f_x = power / 0.1;
    s.initiated = true;
    s.wall_moving = true;
    mm.sample(s);
  }
  return mm.finish(k);
}

GameResult play_game(ProgressiveAlgorithm& alg, const MoveScores& m, int moves = 8) {
  for (int i = 0; i < moves; ++i) alg.add_move(m);
  return alg.end_game();
}

}  // namespace

// --- Each rule's direction, in isolation -------------------------------------

TEST(Progressive, PatientLeadingTheWallShortensMoveTime) {
  // Ahead of the wall by 1 cm all move, no power term: s = 6.0·0.01 = 0.06.
  const MoveScores m = steady_move(0.01, 0.0, kNeutralY);
  ASSERT_TRUE(m.valid);
  EXPECT_NEAR(m.mean_lead_m, 0.01, 1e-12);
  EXPECT_NEAR(m.speed, 0.06, 1e-12);
  EXPECT_EQ(progressive_level(m.deviation, 0.01), 0);

  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  const GameResult g = play_game(alg, m);
  EXPECT_EQ(g.speed_level, 1);
  EXPECT_DOUBLE_EQ(g.alpha_speed, 0.5);  // level sum +1
  EXPECT_TRUE(g.updated);
  // t_m − α·(t_max − t_min)·s = 3 − 0.5·4·0.06
  EXPECT_NEAR(alg.t_m(), 2.88, 1e-12);
  EXPECT_LT(alg.t_m(), 3.0);
  EXPECT_DOUBLE_EQ(alg.k(), kK);  // aim in the dead band: k holds
}

TEST(Progressive, PatientPushedByTheWallLengthensMoveTime) {
  // Behind the wall, hand force opposing the motion: v_x·f_x = −0.2 W.
  const MoveScores m = steady_move(-0.005, -0.2, kNeutralY);
  ASSERT_TRUE(m.valid);
  EXPECT_NEAR(m.mean_power_w, -0.2, 1e-12);
  EXPECT_DOUBLE_EQ(m.mean_lead_m, 0.0);
  EXPECT_NEAR(m.speed, -0.13, 1e-12);  // 0.65·(−0.2)

  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  const GameResult g = play_game(alg, m);
  EXPECT_EQ(g.speed_level, -1);
  EXPECT_DOUBLE_EQ(g.alpha_speed, 0.25);  // level sum −1
  EXPECT_NEAR(alg.t_m(), 3.13, 1e-12);    // 3 + 0.25·4·0.13
  EXPECT_DOUBLE_EQ(alg.k(), kK);
}

TEST(Progressive, PositivePowerBehindTheWallDoesNotChangeMoveTime) {
  // Pushing the wall forward (power > 0) is not penalised and not rewarded: min(P, 0) = 0.
  const MoveScores m = steady_move(-0.001, 0.3, kNeutralY);
  EXPECT_DOUBLE_EQ(m.speed, 0.0);
  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  play_game(alg, m);
  EXPECT_DOUBLE_EQ(alg.t_m(), 3.0);
}

TEST(Progressive, LargeDeviationStiffensTheChannel) {
  // rms y = 2 cm: m_raw = 2.65·0.02 − 8e-5·200 = 0.037 > 0 → m = −8·0.037 = −0.296.
  const MoveScores m = steady_move(0.0, 0.0, 0.02);
  ASSERT_TRUE(m.valid);
  EXPECT_NEAR(m.rms_y_m, 0.02, 1e-12);
  EXPECT_NEAR(m.deviation_raw, 0.037, 1e-12);
  EXPECT_NEAR(m.deviation, -0.296, 1e-12);
  EXPECT_DOUBLE_EQ(m.speed, 0.0);  // at the wall, v·f = 0

  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  const GameResult g = play_game(alg, m);
  EXPECT_EQ(g.deviation_level, -1);
  EXPECT_DOUBLE_EQ(g.alpha_deviation, 0.25);
  EXPECT_NEAR(alg.k(), 200.0 + 0.25 * 350.0 * 0.296, 1e-9);  // 225.9 N/m
  EXPECT_GT(alg.k(), kK);
  EXPECT_DOUBLE_EQ(alg.t_m(), 3.0);
}

TEST(Progressive, GoodAimSoftensTheChannel) {
  // y = 0: m_raw = −8e-5·200 = −0.016 → m = −20·(−0.016) = 0.32.
  const MoveScores m = steady_move(0.0, 0.0, 0.0);
  EXPECT_NEAR(m.deviation, 0.32, 1e-12);

  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  const GameResult g = play_game(alg, m);
  EXPECT_EQ(g.deviation_level, 1);
  EXPECT_DOUBLE_EQ(g.alpha_deviation, 0.5);
  EXPECT_NEAR(alg.k(), 200.0 - 0.5 * 350.0 * 0.32, 1e-9);  // 144 N/m
  EXPECT_LT(alg.k(), kK);
  EXPECT_DOUBLE_EQ(alg.t_m(), 3.0);
}

// --- Dead band ----------------------------------------------------------------

TEST(Progressive, LevelDeadBand) {
  EXPECT_EQ(progressive_level(0.0, 0.01), 0);
  EXPECT_EQ(progressive_level(0.01, 0.01), 0);  // the edges are inside
  EXPECT_EQ(progressive_level(-0.01, 0.01), 0);
  EXPECT_EQ(progressive_level(0.0101, 0.01), 1);
  EXPECT_EQ(progressive_level(-0.0101, 0.01), -1);
  EXPECT_EQ(progressive_level(kNaN, 0.01), 0);
}

TEST(Progressive, TinyScoreGivesLevelZeroAndNoChange) {
  // Lead 1 mm: s = 0.006, inside the dead band.
  const MoveScores m = steady_move(0.001, 0.0, kNeutralY);
  EXPECT_NEAR(m.speed, 0.006, 1e-12);
  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  const GameResult g = play_game(alg, m);
  EXPECT_EQ(g.speed_level, 0);
  EXPECT_EQ(g.deviation_level, 0);
  EXPECT_TRUE(g.updated);  // an update game, but both parameters hold
  EXPECT_DOUBLE_EQ(alg.t_m(), 3.0);
  EXPECT_DOUBLE_EQ(alg.k(), kK);

  // Without the hold the formula applies as is: 3 − α(0)·4·0.006 = 3 − 0.25·0.024.
  ProgressiveParams p;
  p.hold_in_dead_band = false;
  ProgressiveAlgorithm loose(p);
  loose.reset(3.0, kK);
  play_game(loose, m);
  EXPECT_NEAR(loose.t_m(), 3.0 - 0.006, 1e-12);
}

// --- α from the sum of the last three levels ----------------------------------

TEST(Progressive, AlphaTable) {
  const ProgressiveParams p;
  EXPECT_DOUBLE_EQ(p.alpha_for(-3), 1.0);
  EXPECT_DOUBLE_EQ(p.alpha_for(-2), 0.5);
  EXPECT_DOUBLE_EQ(p.alpha_for(-1), 0.25);
  EXPECT_DOUBLE_EQ(p.alpha_for(0), 0.25);
  EXPECT_DOUBLE_EQ(p.alpha_for(1), 0.5);
  EXPECT_DOUBLE_EQ(p.alpha_for(2), 1.0);
  EXPECT_DOUBLE_EQ(p.alpha_for(3), 2.0);
}

TEST(Progressive, AlphaFollowsTheSumOfTheLastThreeGames) {
  const MoveScores ahead = steady_move(0.01, 0.0, kNeutralY);     // level +1
  const MoveScores behind = steady_move(-0.005, -0.2, kNeutralY); // level −1
  const MoveScores even = steady_move(0.0, 0.0, kNeutralY);       // level 0
  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  struct Step {
    const MoveScores* m;
    int level, sum;
    double alpha;
  };
  const Step steps[] = {
      {&ahead, 1, 1, 0.5},    // fewer than three games: the ones there are
      {&ahead, 1, 2, 1.0},    //
      {&ahead, 1, 3, 2.0},    // +1 +1 +1
      {&behind, -1, 1, 0.5},  // +1 +1 −1
      {&behind, -1, -1, 0.25},
      {&behind, -1, -3, 1.0},
      {&even, 0, -2, 0.5},
      {&even, 0, -1, 0.25},
      {&even, 0, 0, 0.25},
  };
  int game = 0;
  for (const Step& s : steps) {
    const GameResult g = play_game(alg, *s.m);
    ++game;
    EXPECT_EQ(g.game, game);
    EXPECT_EQ(g.speed_level, s.level) << "game " << game;
    EXPECT_EQ(g.speed_level_sum, s.sum) << "game " << game;
    EXPECT_DOUBLE_EQ(g.alpha_speed, s.alpha) << "game " << game;
    EXPECT_EQ(g.deviation_level_sum, 0);
  }
}

TEST(Progressive, ThirdGameStepUsesAlphaTwo) {
  // Three leading games: t_m = 3 − 0.5·0.24 − 1.0·0.24 − 2.0·0.24 (4 s range · s = 0.24).
  const MoveScores ahead = steady_move(0.01, 0.0, kNeutralY);
  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  play_game(alg, ahead);
  EXPECT_NEAR(alg.t_m(), 2.88, 1e-12);
  play_game(alg, ahead);
  EXPECT_NEAR(alg.t_m(), 2.64, 1e-12);
  play_game(alg, ahead);
  EXPECT_NEAR(alg.t_m(), 2.16, 1e-12);
}

// --- Update schedule ------------------------------------------------------------

TEST(Progressive, UpdatesOnlyAfterTheScheduledGames) {
  // A slightly leading patient (small steps, never reaching t_min in 20 games).
  const MoveScores ahead = steady_move(0.002, 0.0, kNeutralY);  // s = 0.012
  ProgressiveAlgorithm alg;
  alg.reset(4.5, kK);
  const bool expected[21] = {false, true, true, true, true, true, false, false, true, false, false,
                             true,  false, false, true, false, false, true, false, false, false};
  for (int game = 1; game <= 20; ++game) {
    const double before = alg.t_m();
    const GameResult g = play_game(alg, ahead);
    EXPECT_EQ(g.updated, expected[game]) << "game " << game;
    EXPECT_EQ(g.speed_level, 1) << "levels are recorded after every game";
    EXPECT_DOUBLE_EQ(g.t_m_before, before);
    if (expected[game])
      EXPECT_LT(alg.t_m(), before) << "game " << game;
    else
      EXPECT_DOUBLE_EQ(alg.t_m(), before) << "game " << game;
    EXPECT_DOUBLE_EQ(g.t_m_after, alg.t_m());
  }
  EXPECT_GT(alg.t_m(), 1.0);
}

TEST(Progressive, NoChangeAfterGameSixChangeAfterGameEight) {
  const MoveScores behind = steady_move(-0.005, -0.2, kNeutralY);
  ProgressiveAlgorithm alg;
  alg.reset(1.5, kK);
  for (int i = 0; i < 5; ++i) play_game(alg, behind);
  const double after5 = alg.t_m();
  const GameResult g6 = play_game(alg, behind);
  EXPECT_FALSE(g6.updated);
  EXPECT_DOUBLE_EQ(alg.t_m(), after5);
  play_game(alg, behind);  // 7
  EXPECT_DOUBLE_EQ(alg.t_m(), after5);
  const GameResult g8 = play_game(alg, behind);
  EXPECT_TRUE(g8.updated);
  // Levels −1, −1, −1 → α = 1.0: t_m + 1.0·4·0.13.
  EXPECT_DOUBLE_EQ(g8.alpha_speed, 1.0);
  EXPECT_NEAR(alg.t_m(), after5 + 0.52, 1e-12);
}

TEST(Progressive, ConfigurableScheduleAndSessionReset) {
  ProgressiveParams p;
  p.update_games = {};
  p.update_games[0] = 2;
  p.update_game_count = 1;
  const MoveScores ahead = steady_move(0.01, 0.0, kNeutralY);
  ProgressiveAlgorithm alg(p);
  alg.reset(3.0, kK);
  EXPECT_FALSE(play_game(alg, ahead).updated);
  EXPECT_DOUBLE_EQ(alg.t_m(), 3.0);
  EXPECT_TRUE(play_game(alg, ahead).updated);
  EXPECT_NEAR(alg.t_m(), 3.0 - 1.0 * 4.0 * 0.06, 1e-12);  // sum +2 → α 1.0
  EXPECT_EQ(alg.games(), 2);

  // A new session: game numbers and the level history start again.
  alg.reset(3.0, kK);
  EXPECT_EQ(alg.games(), 0);
  EXPECT_EQ(play_game(alg, ahead).game, 1);
  const GameResult g2 = play_game(alg, ahead);
  EXPECT_EQ(g2.game, 2);
  EXPECT_EQ(g2.speed_level_sum, 2);
}

// --- Bounds -----------------------------------------------------------------------

TEST(Progressive, ClampsAtTheBounds) {
  const MoveScores fast = steady_move(0.05, 0.0, 0.0);    // s = 0.3, m = 0.32
  const MoveScores slow = steady_move(-0.05, -5.0, 0.1);  // s = −3.25, m = −8·0.249
  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  for (int i = 0; i < 5; ++i) play_game(alg, fast);
  EXPECT_DOUBLE_EQ(alg.t_m(), 1.0);
  EXPECT_DOUBLE_EQ(alg.k(), 50.0);
  for (int i = 0; i < 3; ++i) play_game(alg, slow);  // games 6..8, one update
  EXPECT_DOUBLE_EQ(alg.t_m(), 5.0);
  EXPECT_DOUBLE_EQ(alg.k(), 400.0);
}

TEST(Progressive, ResetClampsAndKeepsFiniteValues) {
  ProgressiveAlgorithm alg;
  EXPECT_DOUBLE_EQ(alg.t_m(), 3.0);    // middle of the bounds before reset
  EXPECT_DOUBLE_EQ(alg.k(), 225.0);
  EXPECT_TRUE(alg.reset(2.0, 100.0));
  EXPECT_FALSE(alg.reset(0.2, 1000.0));
  EXPECT_DOUBLE_EQ(alg.t_m(), 1.0);
  EXPECT_DOUBLE_EQ(alg.k(), 400.0);
  EXPECT_FALSE(alg.reset(kNaN, std::numeric_limits<double>::infinity()));
  EXPECT_DOUBLE_EQ(alg.t_m(), 1.0);
  EXPECT_DOUBLE_EQ(alg.k(), 400.0);
}

// --- NaN safety and capacity -------------------------------------------------------

TEST(Progressive, NonFiniteSamplesAreSkippedAndCounted) {
  MoveMetrics clean, dirty;
  clean.begin(kLm);
  dirty.begin(kLm);
  for (int i = 0; i < 100; ++i) {
    MoveSample s;
    s.dt = 1e-3;
    s.x_wall = 0.001 * i;
    s.x = s.x_wall + 0.003;
    s.y = 0.004;
    s.v_x = 0.1;
    s.f_x = 1.0;
    s.initiated = true;
    s.wall_moving = true;
    EXPECT_TRUE(clean.sample(s));
    EXPECT_TRUE(dirty.sample(s));
    MoveSample bad = s;
    switch (i % 7) {
      case 0: bad.x = kNaN; break;
      case 1: bad.y = kNaN; break;
      case 2: bad.x_wall = kNaN; break;
      case 3: bad.v_x = std::numeric_limits<double>::infinity(); break;
      case 4: bad.f_x = kNaN; break;
      case 5: bad.dt = kNaN; break;
      default: bad.dt = 0.0; break;
    }
    EXPECT_FALSE(dirty.sample(bad));
  }
  EXPECT_EQ(dirty.skipped_samples(), 100);
  EXPECT_EQ(dirty.samples(), 100);
  const MoveScores a = clean.finish(kK), b = dirty.finish(kK);
  ASSERT_TRUE(b.valid);
  EXPECT_EQ(b.skipped_samples, 100);
  EXPECT_DOUBLE_EQ(a.speed, b.speed);
  EXPECT_DOUBLE_EQ(a.deviation, b.deviation);
  EXPECT_DOUBLE_EQ(a.duration_s, b.duration_s);
}

TEST(Progressive, BadMovesNeverReachTheParameters) {
  MoveMetrics mm;
  mm.begin(kNaN);  // bad length: every sample skipped
  MoveSample s;
  s.dt = 1e-3;
  EXPECT_FALSE(mm.sample(s));
  EXPECT_FALSE(mm.finish(kK).valid);

  mm.begin(kLm);  // no samples at all
  EXPECT_FALSE(mm.finish(kK).valid);
  mm.sample(s);
  EXPECT_TRUE(mm.finish(kK).valid);
  EXPECT_FALSE(mm.finish(kNaN).valid);  // bad stiffness

  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  MoveScores poisoned = steady_move(0.01, 0.0, kNeutralY);
  poisoned.speed = kNaN;
  EXPECT_FALSE(alg.add_move(poisoned));
  poisoned = steady_move(0.0, 0.0, 0.0);
  poisoned.deviation = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(alg.add_move(poisoned));
  EXPECT_FALSE(alg.add_move(MoveScores{}));  // not valid
  const GameResult g = alg.end_game();
  EXPECT_EQ(g.moves, 0);
  EXPECT_EQ(g.moves_rejected, 3);
  EXPECT_FALSE(g.updated);
  EXPECT_DOUBLE_EQ(alg.t_m(), 3.0);
  EXPECT_DOUBLE_EQ(alg.k(), kK);

  // Huge but finite scores: the step overflows, the bounds hold.
  MoveScores huge = steady_move(0.0, 0.0, 0.0);
  huge.speed = 1e308;
  huge.deviation = -1e308;
  alg.add_move(huge);
  alg.add_move(huge);  // the sum overflows to inf: no level, no update
  const GameResult g2 = alg.end_game();
  EXPECT_EQ(g2.speed_level, 0);
  EXPECT_TRUE(std::isfinite(alg.t_m()));
  EXPECT_TRUE(std::isfinite(alg.k()));
  alg.add_move(huge);
  alg.end_game();  // game 3: mean 1e308, α·range·mean = inf
  EXPECT_DOUBLE_EQ(alg.t_m(), 1.0);
  EXPECT_DOUBLE_EQ(alg.k(), 400.0);
}

TEST(Progressive, MovesBeyondCapacityAreCountedNotUsed) {
  const MoveScores ahead = steady_move(0.01, 0.0, kNeutralY);
  const MoveScores behind = steady_move(-0.005, -0.2, kNeutralY);
  ProgressiveAlgorithm alg;
  alg.reset(3.0, kK);
  for (int i = 0; i < kMaxMovesPerGame; ++i) EXPECT_TRUE(alg.add_move(ahead));
  for (int i = 0; i < 6; ++i) EXPECT_FALSE(alg.add_move(behind));
  const GameResult g = alg.end_game();
  EXPECT_EQ(g.moves, kMaxMovesPerGame);
  EXPECT_EQ(g.moves_dropped, 6);
  EXPECT_NEAR(g.mean_speed, 0.06, 1e-12);  // the dropped moves are not in the mean
}

// --- Params ----------------------------------------------------------------------

TEST(Progressive, ValidateNamesTheField) {
  const auto element_of = [](const ProgressiveParams& p) -> std::string {
    try {
      p.validate("session.yaml");
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), "session.yaml");
      return e.element();
    }
    return "";
  };
  EXPECT_EQ(element_of(ProgressiveParams{}), "");
  ProgressiveParams p;
  p.t_max_s = 0.5;
  EXPECT_EQ(element_of(p), "task.therapy.progressive.t_max_s");
  p = {};
  p.k_min = kNaN;
  EXPECT_EQ(element_of(p), "task.therapy.progressive.k_min");
  p = {};
  p.deviation_gain_poor = 8.0;
  EXPECT_EQ(element_of(p), "task.therapy.progressive.deviation_gain_poor");
  p = {};
  p.alpha[3] = 0.0;
  EXPECT_EQ(element_of(p), "task.therapy.progressive.alpha");
  p = {};
  p.update_games[4] = 4;  // 1, 2, 3, 4, 4: not increasing
  EXPECT_EQ(element_of(p), "task.therapy.progressive.update_games");
  p = {};
  p.update_game_count = backdrive::analysis::kMaxUpdateGames + 1;
  EXPECT_EQ(element_of(p), "task.therapy.progressive.update_games");
  p = {};
  p.dead_band = -0.1;
  EXPECT_EQ(element_of(p), "task.therapy.progressive.dead_band");
  p = {};
  p.hit_radius_m = 0.0;
  EXPECT_EQ(element_of(p), "task.therapy.progressive.hit_radius_m");
  EXPECT_THROW(ProgressiveAlgorithm{p}, ConfigError);
  EXPECT_THROW(MoveMetrics{p}, ConfigError);
}

// --- A small game against hand computation ------------------------------------------

TEST(Progressive, SmallGameMatchesHandComputation) {
  ProgressiveParams p;
  p.hit_radius_m = 0.015;
  MoveMetrics mm(p);

  // Move A, l_m = 0.1 m, four samples of 0.25 s (T = 1 s):
  //   1: x 0.02, wall 0.03 (behind), v·f = 0.1·(−2) = −0.2 W   → Σ P·dt = −0.05
  //   2: x 0.05, wall 0.04 (ahead 0.01)                          → Σ lead·dt = 0.0025
  //   3: x 0.08, wall 0.06 (ahead 0.02)                          →            + 0.005
  //   4: x 0.10, wall 0.10 (at the wall: behind), v = 0, wall stopped
  //   y = ±0.01 → mean y² = 1e-4, rms 0.01
  //   s = 0.65·(−0.05) + 6·0.0075 = 0.0125
  //   m_raw = 2.65·0.01 − 8e-5·200 = 0.0105 > 0 → m = −8·0.0105 = −0.084
  //   moving to target: led the wall 0.5 s of the wall's 0.75 s = 2/3
  //   aiming: 1 − 0.01/0.02 = 0.5; reaching: sample 4 is 0.01 m from the target.
  mm.begin(0.1);
  const MoveSample a[] = {
      {0.25, 0.02, 0.01, 0.03, 0.1, -2.0, true, true},
      {0.25, 0.05, -0.01, 0.04, 0.2, 1.0, true, true},
      {0.25, 0.08, 0.01, 0.06, 0.1, 1.0, true, true},
      {0.25, 0.10, -0.01, 0.10, 0.0, 0.5, true, false},
  };
  for (const auto& s : a) ASSERT_TRUE(mm.sample(s));
  const MoveScores A = mm.finish(200.0);
  ASSERT_TRUE(A.valid);
  EXPECT_NEAR(A.mean_power_w, -0.05, kTol);
  EXPECT_NEAR(A.mean_lead_m, 0.0075, kTol);
  EXPECT_NEAR(A.rms_y_m, 0.01, kTol);
  EXPECT_NEAR(A.speed, 0.0125, kTol);
  EXPECT_NEAR(A.deviation_raw, 0.0105, kTol);
  EXPECT_NEAR(A.deviation, -0.084, kTol);
  EXPECT_DOUBLE_EQ(A.initiated, 1.0);
  EXPECT_NEAR(A.moving_to_target, 2.0 / 3.0, kTol);
  EXPECT_NEAR(A.aiming, 0.5, kTol);
  EXPECT_DOUBLE_EQ(A.reaching, 1.0);
  EXPECT_NEAR(A.reach_fraction, 1.0, kTol);
  EXPECT_NEAR(A.duration_s, 1.0, kTol);

  // Move B, two samples of 0.5 s, robot-initiated, never near the target:
  //   1: x 0.01, wall 0.03, v·f = 0.05·(−4) = −0.2 W → −0.1
  //   2: x 0.06, wall 0.07, v·f = 0.1·(−1) = −0.1 W  → −0.05
  //   mean P = −0.15, lead 0 → s = 0.65·(−0.15) = −0.0975
  //   y 0.002, 0.004 → mean y² = 1e-5, rms = 0.0031622777
  //   m_raw = 2.65·0.0031622777 − 0.016 = −0.0076199642 → m = −20·m_raw = 0.1523992840
  //   moving 0, aiming 1 − 0.0031622777/0.02 = 0.8418861170, reaching 0, reach fraction 0.6
  mm.begin(0.1);
  mm.sample({0.5, 0.01, 0.002, 0.03, 0.05, -4.0, false, true});
  mm.sample({0.5, 0.06, 0.004, 0.07, 0.1, -1.0, false, true});
  const MoveScores B = mm.finish(200.0, false);
  ASSERT_TRUE(B.valid);
  EXPECT_NEAR(B.mean_power_w, -0.15, kTol);
  EXPECT_NEAR(B.speed, -0.0975, kTol);
  EXPECT_NEAR(B.rms_y_m, 0.0031622777, 1e-10);
  EXPECT_NEAR(B.deviation, 0.1523992840, 1e-10);
  EXPECT_DOUBLE_EQ(B.initiated, 0.0);
  EXPECT_DOUBLE_EQ(B.moving_to_target, 0.0);
  EXPECT_NEAR(B.aiming, 0.8418861170, 1e-10);
  EXPECT_DOUBLE_EQ(B.reaching, 0.0);
  EXPECT_NEAR(B.reach_fraction, 0.6, kTol);
  EXPECT_DOUBLE_EQ(mm.finish(200.0, true).reaching, 1.0);  // the game's own hit test

  // Game 1 (an update game) from t_m = 3 s, k = 200 N/m:
  //   mean s = (0.0125 − 0.0975)/2 = −0.0425 → level −1, α(−1) = 0.25
  //   t_m = 3 − 0.25·4·(−0.0425) = 3.0425 s
  //   mean m = (−0.084 + 0.1523992840)/2 = 0.0341996420 → level +1, α(+1) = 0.5
  //   k = 200 − 0.5·350·0.0341996420 = 194.0150626 N/m
  ProgressiveAlgorithm alg(p);
  alg.reset(3.0, 200.0);
  alg.add_move(A);
  alg.add_move(B);
  const GameResult g = alg.end_game();
  EXPECT_EQ(g.game, 1);
  EXPECT_EQ(g.moves, 2);
  EXPECT_NEAR(g.mean_speed, -0.0425, kTol);
  EXPECT_NEAR(g.mean_deviation, 0.0341996420, 1e-10);
  EXPECT_EQ(g.speed_level, -1);
  EXPECT_EQ(g.deviation_level, 1);
  EXPECT_DOUBLE_EQ(g.alpha_speed, 0.25);
  EXPECT_DOUBLE_EQ(g.alpha_deviation, 0.5);
  EXPECT_TRUE(g.updated);
  EXPECT_DOUBLE_EQ(g.t_m_before, 3.0);
  EXPECT_DOUBLE_EQ(g.k_before, 200.0);
  EXPECT_NEAR(g.t_m_after, 3.0425, kTol);
  EXPECT_NEAR(g.k_after, 194.0150626, 1e-7);
  EXPECT_NEAR(g.initiated, 0.5, kTol);
  EXPECT_NEAR(g.moving_to_target, 1.0 / 3.0, kTol);
  EXPECT_NEAR(g.aiming, (0.5 + 0.8418861170) / 2.0, 1e-10);
  EXPECT_NEAR(g.reaching, 0.5, kTol);

  // Game 2, the same two moves: level sums −2 and +2 → α 0.5 and 1.0.
  //   t_m = 3.0425 + 0.5·4·0.0425 = 3.1275 s
  //   k = 194.0150626 − 1.0·350·0.0341996420 = 182.0451879 N/m
  alg.add_move(A);
  alg.add_move(B);
  const GameResult g2 = alg.end_game();
  EXPECT_DOUBLE_EQ(g2.alpha_speed, 0.5);
  EXPECT_DOUBLE_EQ(g2.alpha_deviation, 1.0);
  EXPECT_NEAR(alg.t_m(), 3.1275, kTol);
  EXPECT_NEAR(alg.k(), 182.0451879, 1e-7);
}
