#include "fist/tasks/pointmaze/maze_data.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fist/common/error.h"
#include "fist/common/test_support.h"
#include "fist/data/hdf5_io.h"
#include "fist/tasks/pointmaze/point_maze.h"

namespace fist {

// Whether the point's centre at qpos (x, y) lies inside wall cell (i, j)'s box, which spans
// world [i + 0.5, i + 1.5] x [j + 0.5, j + 1.5], i.e. qpos [i - 0.7, i + 0.3] x [j - 0.7, j + 0.3].
static bool inside_cell(double x, double y, const MazeCell& c) {
  return x > c.row - 0.7 && x < c.row + 0.3 && y > c.col - 0.7 && y < c.col + 0.3;
}

TEST(MazeData, NeverEntersTheBlockedCellsOfEachBlockedLayout) {
  const auto large = MazeLayout::builtin("large");
  for (const auto& name : maze_region_names()) {
    const auto& region = maze_region(name);
    const auto blocked = MazeLayout::builtin(region.blocked_layout);
    std::vector<MazeCell> blocked_cells;
    for (const auto& c : large.free_cells())
      if (blocked.is_wall(c.row, c.col)) blocked_cells.push_back(c);
    ASSERT_FALSE(blocked_cells.empty());
    MazeDataConfig config;
    config.transitions = 200000;
    config.seed = 3;
    const Dataset d = generate_maze_data(blocked, config);
    ASSERT_EQ(d.size(), config.transitions);
    for (int64_t t = 0; t < d.size(); ++t) {
      const double x = d.observations.at(t, 0), y = d.observations.at(t, 1);
      for (const auto& c : blocked_cells)
        ASSERT_FALSE(inside_cell(x, y, c)) << name << ": row " << t << " at (" << x << ", " << y << ") is in cell ("
                                           << c.row << ", " << c.col << ")";
    }
  }
}

TEST(MazeData, EpisodesEndWhereTheGoalChangesAndTheStateNeverJumps) {
  MazeDataConfig config;
  config.transitions = 50000;
  config.seed = 1;
  const Dataset d = generate_maze_data(MazeLayout::builtin("large"), config);
  const auto& goal = d.infos.at("goal");
  int64_t boundaries = 0;
  for (int64_t t = 0; t + 1 < d.size(); ++t) {
    const bool goal_changes = goal.at(t, 0) != goal.at(t + 1, 0) || goal.at(t, 1) != goal.at(t + 1, 1);
    EXPECT_EQ(goal_changes, d.timeouts[t] == 1) << "row " << t;
    boundaries += d.timeouts[t];
    // One step moves at most dt * (max speed + one step of full thrust): no teleports across goals.
    EXPECT_LE(std::abs(d.observations.at(t + 1, 0) - d.observations.at(t, 0)), 0.0525) << "row " << t;
    EXPECT_LE(std::abs(d.observations.at(t + 1, 1) - d.observations.at(t, 1)), 0.0525) << "row " << t;
    EXPECT_EQ(d.terminals[t], 0);
  }
  EXPECT_EQ(d.timeouts.back(), 1);
  EXPECT_GT(boundaries, 50);  // goals are reached and resampled
  // Episodes are capped at 800 steps.
  for (const auto& e : split_episodes(d)) EXPECT_LE(e.length(), 801);
}

TEST(MazeData, SameSeedSameDataOtherSeedOtherData) {
  MazeDataConfig config;
  config.transitions = 5000;
  const auto layout = MazeLayout::builtin("left-blocked");
  config.seed = 11;
  const Dataset a = generate_maze_data(layout, config), b = generate_maze_data(layout, config);
  EXPECT_TRUE(a == b);
  config.seed = 12;
  EXPECT_FALSE(a == generate_maze_data(layout, config));
}

TEST(MazeData, GeneratedDatasetRoundTripsBitExactThroughHdf5) {
  for (Precision p : {Precision::Float32, Precision::Float64}) {
    MazeDataConfig config;
    config.transitions = 20000;
    config.precision = p;
    const Dataset d = generate_maze_data(MazeLayout::builtin("left-blocked"), config);
    const std::string path = test_path("maze_roundtrip.h5");
    write_d4rl(path, d);
    const Dataset back = read_dataset(path);
    EXPECT_TRUE(back == d);
    EXPECT_EQ(back.infos.size(), 3u);
    std::remove(path.c_str());
  }
}

TEST(MazeDemos, ReachTheRegionTargetAndRespectTheMinimumLength) {
  const auto large = MazeLayout::builtin("large");
  MazeDemoConfig config;
  config.count = 10;
  config.min_length = 150;
  const auto& region = maze_region("left");
  const Dataset demos = generate_maze_demos(large, region.target, config);
  const auto episodes = split_episodes(demos);
  ASSERT_EQ(episodes.size(), 10u);
  for (const auto& e : episodes) {
    EXPECT_GE(e.length(), 150);
    EXPECT_EQ(demos.terminals[e.end - 1], 1);
    const double x = demos.observations.at(e.end - 1, 0), y = demos.observations.at(e.end - 1, 1);
    EXPECT_LT(std::hypot(x - region.target.row, y - region.target.col), 0.1 + 0.15);
  }
  const std::string cell = "(" + std::to_string(region.target.row) + ", " + std::to_string(region.target.col) + ")";
  expect_error([&] { generate_maze_demos(MazeLayout::builtin("left-blocked"), region.target, config); },
               {"demo target cell " + cell, "is a wall", "'left-blocked'"});
}

}  // namespace fist
