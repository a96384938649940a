#include "fist/evaluation/maze_evaluation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fist/agents/oracle_policy.h"

namespace fist {

TEST(MazeEvaluation, OracleSucceedsEverywhereAndRunsAreDeterministic) {
  const auto large = MazeLayout::builtin("large");
  MazeEvaluationConfig c;
  c.starts = 5;
  c.runs = 3;
  c.target = {3.0, 10.0};
  c.seed = 4;
  OraclePolicy oracle(large, c.target, 7);
  const auto a = evaluate_maze(large, oracle, c);
  ASSERT_EQ(a.episodes.size(), 15u);
  EXPECT_EQ(a.summary.success_rate, 1.0);
  EXPECT_EQ(a.summary.success_std, 0.0);
  for (const auto& e : a.episodes) {
    EXPECT_TRUE(e.success);
    EXPECT_LT(e.length, c.max_steps);
    EXPECT_EQ(static_cast<int>(e.path.size()), e.length + 1);
    EXPECT_LE(std::hypot(e.path.back()[0] - 3.0, e.path.back()[1] - 10.0), 0.5);
  }
  // The same seed gives the same episodes whatever the batch size.
  OraclePolicy one_at_a_time(large, c.target, 1);
  const auto b = evaluate_maze(large, one_at_a_time, c);
  for (size_t k = 0; k < a.episodes.size(); ++k) EXPECT_EQ(a.episodes[k].length, b.episodes[k].length) << k;
  EXPECT_EQ(a.start_states, b.start_states);
  c.seed = 5;
  EXPECT_NE(maze_start_states(large, c), a.start_states);
}

TEST(MazeEvaluation, FailedEpisodesCountTheCap) {
  const auto large = MazeLayout::builtin("large");
  MazeEvaluationConfig c;
  c.starts = 3;
  c.runs = 2;
  c.max_steps = 50;  // too short to cross the maze
  c.target = {3.0, 10.0};
  OraclePolicy oracle(large, c.target, 6);
  const auto r = evaluate_maze(large, oracle, c);
  for (const auto& e : r.episodes)
    if (!e.success) EXPECT_EQ(e.length, 50);
  EXPECT_LT(r.summary.success_rate, 1.0);
}

TEST(MazeEvaluation, SummaryStatisticsAcrossRuns) {
  // Two runs of two starts: run 0 lengths 10, 30 (both succeed); run 1 lengths 20, 100 (one fails).
  std::vector<EpisodeOutcome> e = {{0, 0, 10, true, {}}, {0, 1, 20, true, {}}, {1, 0, 30, true, {}},
                                   {1, 1, 100, false, {}}};
  const auto s = summarize(e, 2);
  EXPECT_DOUBLE_EQ(s.mean_length, (20.0 + 60.0) / 2);
  EXPECT_DOUBLE_EQ(s.length_stderr, std::sqrt(((20.0 - 40) * (20 - 40) + (60.0 - 40) * (60 - 40)) / 1) / std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(s.success_rate, 0.75);
  EXPECT_DOUBLE_EQ(s.success_std, 0.25);
}

}  // namespace fist

#include "fist/envs/maze_data.h"

namespace fist {

TEST(MazeEvaluation, CanStartFromTheDemosFirstStates) {
  const auto large = MazeLayout::builtin("large");
  MazeDemoConfig dc;
  dc.count = 3;
  const Dataset demos = generate_maze_demos(large, {3, 10}, dc);
  const auto starts = demo_start_states(demos);
  ASSERT_EQ(starts.size(), 3u);
  EXPECT_EQ(starts[0][0], demos.observations.at(0, 0));
  MazeEvaluationConfig c;
  c.runs = 2;
  c.target = {3.0, 10.0};
  c.given_starts = starts;
  OraclePolicy oracle(large, c.target, 6);
  const auto r = evaluate_maze(large, oracle, c);
  EXPECT_EQ(r.start_states, starts);
  EXPECT_EQ(r.episodes.size(), 6u);
  EXPECT_EQ(r.config.starts, 3);
}

}  // namespace fist
