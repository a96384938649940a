#include "fist/tasks/pointmaze/point_maze.h"

#include <gtest/gtest.h>

#include <cmath>

namespace fist {

TEST(PointMaze, ResetDrawsAFreeCellWithSmallNoise) {
  PointMaze env(MazeLayout::builtin("large"));
  EXPECT_EQ(env.observation_size(), 4);
  EXPECT_EQ(env.action_size(), 2);
  for (uint64_t seed = 0; seed < 50; ++seed) {
    env.reset(seed);
    const auto p = env.position();
    const MazeCell c = MazeLayout::cell_of(p[0], p[1]);
    EXPECT_TRUE(env.layout().is_free(c));
    EXPECT_LE(std::abs(p[0] - c.row), 0.1);
    EXPECT_LE(std::abs(p[1] - c.col), 0.1);
    EXPECT_LT(std::abs(env.velocity()[0]), 0.6);
  }
}

TEST(PointMaze, SameSeedSameRollout) {
  PointMaze a(MazeLayout::builtin("large")), b(MazeLayout::builtin("large"));
  a.reset(9);
  b.reset(9);
  const double act[2] = {0.3, -0.7};
  for (int t = 0; t < 100; ++t) {
    a.step(act);
    b.step(act);
  }
  EXPECT_EQ(a.state(), b.state());
}

TEST(PointMaze, ActionsAndVelocitiesAreClipped) {
  PointMaze a(MazeLayout::builtin("large")), b(MazeLayout::builtin("large"));
  a.reset_to(3, 3);
  b.reset_to(3, 3);
  const double big[2] = {7.0, -3.0}, unit[2] = {1.0, -1.0};
  a.step(big);
  b.step(unit);
  EXPECT_EQ(a.state(), b.state());
  // A velocity far above the limit is clipped to 5 before the step.
  a.reset_to(3, 3, 50.0, 0.0);
  const double zero[2] = {0, 0};
  a.step(zero);
  EXPECT_LE(a.velocity()[0], PointMaze::kMaxSpeed);
  EXPECT_NEAR(a.position()[0], 3 + 0.01 * a.velocity()[0], 1e-9);
}

TEST(PointMaze, WallsStopThePoint) {
  // Cell (1, 1) of LARGE has a wall at (0, 1): pushing toward -x must stop at the wall's face.
  PointMaze env(MazeLayout::builtin("large"));
  env.reset_to(1, 1);
  const double push[2] = {-1.0, 0.0};
  double min_x = 10;
  for (int t = 0; t < 500; ++t) {
    env.step(push);
    min_x = std::min(min_x, env.position()[0]);
  }
  // The wall box (0, 1) spans world x in [0.5, 1.5]; the point (radius 0.1) at world x = qpos + 1.2
  // stops near world 1.6, qpos 0.4.
  EXPECT_GT(min_x, 0.35);
  EXPECT_LT(min_x, 0.45);
}

TEST(PointMaze, StateRestoresBitExactly) {
  PointMaze env(MazeLayout::builtin("large"));
  env.reset(4);
  const double act[2] = {-1.0, 0.4};
  for (int t = 0; t < 30; ++t) env.step(act);
  const auto saved = env.state();
  for (int t = 0; t < 40; ++t) env.step(act);
  const auto expected = env.state();
  env.set_state(saved);
  for (int t = 0; t < 40; ++t) env.step(act);
  EXPECT_EQ(env.state(), expected);
}

TEST(PointMaze, SuccessWithinHalfAUnit) {
  PointMaze env(MazeLayout::builtin("large"));
  env.set_target(3, 10);
  env.reset_to(3.3, 10.3);
  EXPECT_TRUE(env.success());
  env.reset_to(3.4, 10.4);
  EXPECT_FALSE(env.success());
}

TEST(PointMaze, MjcfHasOneBoxPerWall) {
  const auto layout = MazeLayout::builtin("large");
  const std::string xml = PointMazeModel::mjcf(layout);
  size_t boxes = 0;
  for (size_t at = 0; (at = xml.find("type=\"box\"", at)) != std::string::npos; ++at) ++boxes;
  EXPECT_EQ(boxes, layout.wall_cells().size());
  EXPECT_NE(xml.find("timestep=\"0.01\""), std::string::npos);
}

}  // namespace fist
