#include "fist/tasks/pointmaze/waypoint_controller.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fist/tasks/pointmaze/point_maze.h"

namespace fist {

// The unnoised controller (no action noise; waypoint noise as D4RL) drives from the centre of
// every free cell of LARGE to every other free cell within 800 steps.
TEST(WaypointController, ReachesEveryCellFromEveryCellOfLarge) {
  const auto layout = MazeLayout::builtin("large");
  auto model = std::make_shared<PointMazeModel>(layout);
  PointMaze env(model);
  WaypointController controller(layout);
  Rng rng(1);
  int worst = 0, pairs = 0;
  for (const auto& from : layout.free_cells()) {
    for (const auto& to : layout.free_cells()) {
      if (from == to) continue;
      env.reset_to(from.row, from.col);
      controller.clear();
      const std::array<double, 2> target{double(to.row), double(to.col)};
      double action[2];
      int steps = 0;
      bool done = false;
      for (; steps < 800 && !done; ++steps) {
        done = controller.act(env.position(), env.velocity(), target, rng, action);
        if (!done) env.step(action);
      }
      ASSERT_TRUE(done) << "from (" << from.row << "," << from.col << ") to (" << to.row << "," << to.col << ")";
      worst = std::max(worst, steps);
      ++pairs;
    }
  }
  EXPECT_EQ(pairs, 46 * 45);
  RecordProperty("worst_steps", worst);
}

TEST(WaypointController, PlanFollowsAShortestGridRoute) {
  const auto layout = MazeLayout::builtin("large");
  WaypointController controller(layout);
  Rng rng(0);
  controller.replan({1, 1}, {3, 10}, rng);
  const auto& w = controller.waypoints();
  // Intermediate waypoints: one per cell between start and target cells, then the exact target.
  EXPECT_EQ(static_cast<int>(w.size()), controller.grid_distance({1, 1}, {3, 10}));
  EXPECT_EQ(w.back()[0], 3);
  EXPECT_EQ(w.back()[1], 10);
  for (size_t k = 0; k + 1 < w.size(); ++k) {
    const MazeCell c{static_cast<int>(std::ceil(w[k][0] - 1e-12)), static_cast<int>(std::ceil(w[k][1] - 1e-12))};
    EXPECT_TRUE(layout.is_free(c));
    EXPECT_LE(c.row - w[k][0], 0.2 + 1e-12);
  }
  EXPECT_EQ(controller.grid_distance({1, 1}, {1, 2}), 1);
  EXPECT_EQ(controller.grid_distance({1, 1}, {0, 0}), -1);
}

TEST(WaypointController, OracleLookaheadIsDeterministicAndMovesTowardTheTarget) {
  const auto layout = MazeLayout::builtin("large");
  OracleLookahead oracle(layout);
  const double obs[4] = {1.0, 1.0, 0.0, 0.0};
  double a[4], b[4];
  oracle.predict(obs, {1.0, 4.0}, 10, a);
  oracle.predict(obs, {1.0, 4.0}, 10, b);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(a[k], b[k]);
  EXPECT_GT(a[1], 1.05);        // moved along +y toward the target
  EXPECT_NEAR(a[0], 1.0, 0.1);  // stayed in the corridor
}

}  // namespace fist
