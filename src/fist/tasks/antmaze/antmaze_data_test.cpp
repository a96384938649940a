#include "fist/tasks/antmaze/antmaze_data.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "fist/common/atomic_file.h"
#include "fist/common/test_support.h"
#include "fist/data/hdf5_io.h"
#include "fist/tasks/antmaze/ant_maze.h"

namespace fist {

namespace fs = std::filesystem;

namespace {

AntMazeEpisodeConfig short_episodes(int rows) {
  AntMazeEpisodeConfig c;
  c.rows = rows;
  return c;
}

fs::path scratch(const std::string& name) {
  return fs::path(test_path("antmaze_" + name));
}

}  // namespace

TEST(AntMazeData, EpisodesHaveD4RLsKeysAndAreSplitByTimeouts) {
  const auto model = std::make_shared<const AntMazeModel>(MazeLayout::builtin("large"));
  const Dataset d = generate_antmaze_episodes(model, 0, 2, 5, short_episodes(60));
  ASSERT_EQ(d.size(), 120);
  EXPECT_EQ(d.observation_dim(), 29);
  EXPECT_EQ(d.action_dim(), 8);
  for (const char* key : {"goal", "qpos", "qvel", "fallen"}) ASSERT_TRUE(d.infos.count(key)) << key;
  EXPECT_EQ(d.infos.at("qpos").cols, 15);
  EXPECT_EQ(d.infos.at("qvel").cols, 14);
  const auto episodes = split_episodes(d);
  ASSERT_EQ(episodes.size(), 2u);
  EXPECT_EQ(episodes[0].end, 60);
  for (int64_t t = 0; t < d.size(); ++t) {
    EXPECT_EQ(d.timeouts[t], t % 60 == 59 ? 1 : 0);
    EXPECT_EQ(d.terminals[t], 0);
    for (int k = 0; k < 15; ++k) ASSERT_EQ(d.infos.at("qpos").at(t, k), d.observations.at(t, k));
    for (int k = 0; k < 8; ++k) ASSERT_LE(std::abs(d.actions.at(t, k)), 1.0);
    const double dx = d.observations.at(t, 0) - d.infos.at("goal").at(t, 0);
    const double dy = d.observations.at(t, 1) - d.infos.at("goal").at(t, 1);
    EXPECT_EQ(d.rewards[t], std::hypot(dx, dy) <= 0.5 ? 1.0 : 0.0);
    EXPECT_EQ(d.infos.at("fallen").at(t, 0), d.observations.at(t, 2) < AntMaze::kFallenHeight ? 1.0 : 0.0);
  }
  // The goal is fixed within an episode and lies in another cell than the start.
  EXPECT_EQ(d.infos.at("goal").at(0, 0), d.infos.at("goal").at(59, 0));
  EXPECT_NE(AntMazeGrid::cell_of(d.infos.at("goal").at(0, 0), d.infos.at("goal").at(0, 1)),
            AntMazeGrid::cell_of(d.observations.at(0, 0), d.observations.at(0, 1)));
}

TEST(AntMazeData, SameDataWhateverTheShardsAndWorkers) {
  const MazeLayout large = MazeLayout::builtin("large");
  AntMazeDataConfig c;
  c.episodes = 4;
  c.episode = short_episodes(40);
  c.seed = 2;
  c.episodes_per_shard = 1;
  c.workers = 2;
  const fs::path a = scratch("shards_a"), b = scratch("shards_b");
  const auto sa = generate_antmaze_dataset(large, a.string(), c);
  c.episodes_per_shard = 3;
  c.workers = 1;
  const auto sb = generate_antmaze_dataset(large, b.string(), c);
  EXPECT_EQ(sa.shards_made, 4);
  EXPECT_EQ(sb.shards_made, 2);
  const Dataset da = read_d4rl((a / "antmaze_data.h5").string());
  const Dataset db = read_d4rl((b / "antmaze_data.h5").string());
  EXPECT_EQ(da.size(), 160);
  EXPECT_TRUE(da == db);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(AntMazeData, RerunKeepsTheShardsAndOtherSettingsAreRefused) {
  const MazeLayout large = MazeLayout::builtin("large");
  AntMazeDataConfig c;
  c.episodes = 2;
  c.episodes_per_shard = 1;
  c.episode = short_episodes(30);
  const fs::path dir = scratch("rerun");
  generate_antmaze_dataset(large, dir.string(), c);
  const Dataset first = read_d4rl((dir / "antmaze_data.h5").string());
  fs::remove(dir / "shards" / "001.h5");  // as if killed before the second shard was written
  const auto again = generate_antmaze_dataset(large, dir.string(), c);
  EXPECT_EQ(again.shards_kept, 1);
  EXPECT_EQ(again.shards_made, 1);
  EXPECT_TRUE(read_d4rl((dir / "antmaze_data.h5").string()) == first);
  c.episode.action_noise = 0.1;
  expect_error([&] { generate_antmaze_dataset(large, dir.string(), c); }, {(dir / "shards").string(), "other settings"});
  fs::remove_all(dir);
}

TEST(AntMazeData, BlockedLayoutDataNeverEntersTheRegion) {
  const MazeLayout large = MazeLayout::builtin("large");
  for (const auto& name : maze_region_names()) {
    const MazeLayout blocked = MazeLayout::builtin(maze_region(name).blocked_layout);
    const auto model = std::make_shared<const AntMazeModel>(blocked);
    const Dataset d = generate_antmaze_episodes(model, 0, 3, 9, short_episodes(300));
    for (int64_t t = 0; t < d.size(); ++t) {
      const MazeCell c = AntMazeGrid::cell_of(d.observations.at(t, 0), d.observations.at(t, 1));
      ASSERT_TRUE(blocked.is_free(c)) << name << ": row " << t << " in cell (" << c.row << ", " << c.col << ")";
      const MazeCell g = AntMazeGrid::cell_of(d.infos.at("goal").at(t, 0), d.infos.at("goal").at(t, 1));
      ASSERT_TRUE(blocked.is_free(g));
    }
  }
}

TEST(AntMazeDemos, StartOutsideTheRegionAndEndAtItsTarget) {
  const MazeLayout large = MazeLayout::builtin("large");
  const MazeRegion& region = maze_region("left");
  const MazeLayout blocked = MazeLayout::builtin(region.blocked_layout);
  AntMazeDemoConfig c;
  c.count = 2;
  c.seed = 4;
  const Dataset demos = generate_antmaze_demos(large, blocked, region.target, c);
  const auto episodes = split_episodes(demos);
  ASSERT_EQ(episodes.size(), 2u);
  const auto target = AntMazeGrid::centre(region.target);
  for (const auto& e : episodes) {
    EXPECT_GE(e.length(), c.min_length);
    EXPECT_TRUE(blocked.is_free(AntMazeGrid::cell_of(demos.observations.at(e.begin, 0), demos.observations.at(e.begin, 1))));
    const double* last = demos.observations.row(e.end - 1);
    EXPECT_LE(std::hypot(last[0] - target[0], last[1] - target[1]), 0.5);
    EXPECT_EQ(demos.terminals[static_cast<size_t>(e.end - 1)], 1);
  }
  expect_error([&] { generate_antmaze_demos(large, blocked, {0, 0}, c); }, {"target cell (0, 0)", "wall"});
}

}  // namespace fist
