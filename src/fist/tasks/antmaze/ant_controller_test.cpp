#include "fist/tasks/antmaze/ant_controller.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fist/tasks/antmaze/ant_maze.h"

namespace fist {
namespace {

MazeLayout open_room() {
  std::string text = "##########\\";
  for (int i = 0; i < 8; ++i) text += "#OOOOOOOO#\\";
  return MazeLayout::parse(text + "##########", "room");
}

// How far (rad) the walking direction lies off the torso's nearest axis after walking 10 s along
// the world's diagonal from a start facing +x, i.e. along a leg's diagonal.
double misalignment_after_walking_diagonally(const AntGaitConfig& config) {
  const AntGait gait(config);
  AntMaze env(open_room());
  Rng rng(3);
  env.reset_at(14.0, 14.0, rng);
  const std::array<double, 2> d{std::sqrt(0.5), std::sqrt(0.5)};
  double obs[29], action[8];
  for (int t = 0; t < 100; ++t) {
    env.observation(obs);
    gait.act(obs, d, action);
    env.step(action);
  }
  env.observation(obs);
  const double w = obs[3], x = obs[4], y = obs[5], z = obs[6];
  const double yaw = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  const double quarter = 3.14159265358979323846 / 2, heading = std::atan2(d[1], d[0]) - yaw;
  return std::abs(heading - quarter * std::round(heading / quarter));
}

}  // namespace

TEST(AntGait, WalksEveryWayAtOverSevenTenthsOfAMetreASecondWithoutFalling) {
  const MazeLayout room = open_room();
  const AntGait gait;
  for (int k = 0; k < 8; ++k) {
    const double angle = k * 3.14159265358979323846 / 4;
    const std::array<double, 2> d{std::cos(angle), std::sin(angle)};
    AntMaze env(room);
    Rng rng(static_cast<uint64_t>(k));
    env.reset_at(14.0, 14.0, rng);
    double obs[29], action[8];
    bool fell = false;
    for (int t = 0; t < 100; ++t) {
      env.observation(obs);
      gait.act(obs, d, action);
      for (double a : action) ASSERT_LE(std::abs(a), 1.0);
      env.step(action);
      fell = fell || env.fallen();
    }
    const auto p = env.position();
    const double progress = (p[0] - 14.0) * d[0] + (p[1] - 14.0) * d[1];
    EXPECT_FALSE(fell) << "direction " << k;
    EXPECT_GT(progress / 10.0, 0.7) << "direction " << k << ": m/s along the direction";
  }
}

TEST(AntGait, TurnsItsTorsoSoThatTheWalkLiesBetweenTwoLegs) {
  AntGaitConfig straight;
  straight.turn_gain = 0;
  // From pi/4 off: the turning trot ends within 0.2 rad of an axis, half or less of what the
  // torso's own drift leaves without turning.
  const double turning = misalignment_after_walking_diagonally(AntGaitConfig{});
  const double not_turning = misalignment_after_walking_diagonally(straight);
  EXPECT_LT(turning, 0.2);
  EXPECT_LT(turning, 0.5 * not_turning);
}

TEST(AntNavigator, ReachesAGoalTwoCellsAwayWithTheDatasNoise) {
  const MazeLayout large = MazeLayout::builtin("large");
  const AntNavigator navigator(large);
  AntMaze env(large);
  Rng rng(7);
  env.reset(rng);  // cell (1, 1), the origin
  const std::array<double, 2> goal{8.5, 0.5};  // in cell (1, 3)
  env.set_target(goal[0], goal[1]);
  double obs[29], action[8];
  int t = 0;
  bool fell = false;
  for (; t < 1000 && !env.success(); ++t) {
    env.observation(obs);
    navigator.act(obs, goal, action);
    for (double& a : action) a = std::clamp(a + 0.2 * rng.normal(), -1.0, 1.0);
    env.step(action);
    fell = fell || env.fallen();
  }
  EXPECT_TRUE(env.success()) << "ended at " << env.position()[0] << ", " << env.position()[1];
  EXPECT_FALSE(fell);
  EXPECT_LT(t, 300);
}

TEST(AntNavigator, RoutesAroundWallsThroughCellCentres) {
  const MazeLayout large = MazeLayout::builtin("large");
  const AntNavigator navigator(large);
  // From cell (1, 1) to cell (3, 1): the route goes down column 1, whose next cell is (2, 1).
  const auto w = navigator.waypoint({0.3, 0.2}, {0.0, 8.0});
  EXPECT_DOUBLE_EQ(w[0], 0.0);
  EXPECT_DOUBLE_EQ(w[1], 4.0);
  // Far to the side of the line toward the next cell: back to this cell's centre first.
  const auto back = navigator.waypoint({1.8, 0.0}, {0.0, 8.0});
  EXPECT_DOUBLE_EQ(back[0], 0.0);
  EXPECT_DOUBLE_EQ(back[1], 0.0);
  // In the goal's cell: the goal itself.
  const auto last = navigator.waypoint({0.2, 7.0}, {0.5, 8.5});
  EXPECT_DOUBLE_EQ(last[0], 0.5);
  EXPECT_DOUBLE_EQ(last[1], 8.5);
}

TEST(AntNavigator, HasNoHiddenStateARestoredEpisodeContinuesIdentically) {
  const MazeLayout large = MazeLayout::builtin("large");
  const AntNavigator navigator(large);
  AntMaze env(large);
  Rng rng(11);
  env.reset(rng);
  const std::array<double, 2> goal{0.5, 16.5};
  double obs[29], action[8];
  for (int t = 0; t < 60; ++t) {
    env.observation(obs);
    navigator.act(obs, goal, action);
    env.step(action);
  }
  const auto saved = env.state();
  std::vector<std::vector<double>> first;
  for (int t = 0; t < 40; ++t) {
    env.observation(obs);
    navigator.act(obs, goal, action);
    env.step(action);
    first.push_back(env.observation());
  }
  // A second navigator that never saw the first 60 steps picks up from the state alone.
  const AntNavigator fresh(large);
  env.set_state(saved);
  for (int t = 0; t < 40; ++t) {
    env.observation(obs);
    fresh.act(obs, goal, action);
    env.step(action);
    EXPECT_EQ(env.observation(), first[static_cast<size_t>(t)]) << "step " << t;
  }
}

TEST(AntNavigatorTrials, SameResultsWhateverTheWorkers) {
  AntNavigatorTrialConfig c;
  c.pairs = 4;
  c.max_steps = 150;
  c.action_noise = 0.2;
  c.workers = 1;
  const auto one = run_ant_navigator_trials(MazeLayout::builtin("large"), c);
  c.workers = 2;
  const auto two = run_ant_navigator_trials(MazeLayout::builtin("large"), c);
  ASSERT_EQ(one.trials.size(), 4u);
  for (size_t p = 0; p < 4; ++p) {
    EXPECT_EQ(one.trials[p].steps, two.trials[p].steps);
    EXPECT_EQ(one.trials[p].distance, two.trials[p].distance);
    EXPECT_EQ(one.trials[p].goal, two.trials[p].goal);
    EXPECT_NE(one.trials[p].route_cells, 0);
  }
}

}  // namespace fist
