#include "fist/evaluation/rollout.h"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "fist/common/error.h"
#include "fist/common/test_support.h"

#include "fist/experiments/task.h"
#include "fist/tasks/pointmaze/oracle_policy.h"
#include "fist/tasks/pointmaze/pointmaze_task.h"

namespace fist {
namespace {

const std::vector<MetricSpec> kLengthAndSuccess = {
    {"length", "length", false, MetricSpread::StandardError, 1, 2000, 0},
    {"success", "success", true, MetricSpread::Deviation, 2, 0, 1}};

// The paper's PointMaze scene of the Left region: the LARGE maze, target cell (3, 10).
EvaluationScene left_scene() { return make_pointmaze_task()->scene("left"); }

EpisodeRecord episode(int start, int run, double length, double success) {
  EpisodeRecord e;
  e.start = start;
  e.run = run;
  e.steps = static_cast<int>(length);
  e.metrics = {length, success};
  return e;
}

}  // namespace

TEST(Rollout, SummarySpreadsEachMetricAsItsSpecSays) {
  // Two runs of two starts: run 0 lengths 10, 30 (both succeed); run 1 lengths 20, 100 (one fails).
  const std::vector<EpisodeRecord> e = {episode(0, 0, 10, 1), episode(0, 1, 20, 1), episode(1, 0, 30, 1),
                                        episode(1, 1, 100, 0)};
  const auto s = summarize(e, 2, kLengthAndSuccess);
  ASSERT_EQ(s.metrics.size(), 2u);
  EXPECT_DOUBLE_EQ(s.metrics[0].mean, (20.0 + 60.0) / 2);
  // Standard error: the sample std of the run means (20, 60) over sqrt(runs).
  EXPECT_DOUBLE_EQ(s.metrics[0].spread, std::sqrt((20.0 * 20.0 + 20.0 * 20.0) / 1) / std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(s.metrics[1].mean, 0.75);
  EXPECT_DOUBLE_EQ(s.metrics[1].spread, 0.25);  // population std of the run means (1, 0.5)
}

TEST(Rollout, EpisodesEndWhenTheScorerSaysDone) {
  const EvaluationScene scene = left_scene();
  const auto starts = scene.starts("random", Dataset(), 4, 3);
  RolloutConfig c;
  c.runs = 2;
  OraclePolicy oracle(MazeLayout::builtin("large"), {3.0, 10.0}, 8);
  const auto r = run_rollouts(scene.environment, scene.scorer, kLengthAndSuccess, oracle, starts, c);
  ASSERT_EQ(r.episodes.size(), 8u);
  for (const auto& e : r.episodes) {
    EXPECT_EQ(e.metrics[1], 1.0);
    EXPECT_EQ(e.metrics[0], e.steps);
    EXPECT_LT(e.steps, c.max_steps);
    // The observations recorded: the start and one after every step; the last within 0.5 of the target.
    ASSERT_EQ(e.observations.size(), static_cast<size_t>(4 * (e.steps + 1)));
    const double* last = &e.observations[e.observations.size() - 4];
    EXPECT_LE(std::hypot(last[0] - 3.0, last[1] - 10.0), 0.5);
    // One step earlier it was not there yet: the episode ended on the first success.
    const double* before = last - 4;
    EXPECT_GT(std::hypot(before[0] - 3.0, before[1] - 10.0), 0.5);
  }
  EXPECT_EQ(r.env_steps, r.episodes[0].steps + r.episodes[1].steps + r.episodes[2].steps + r.episodes[3].steps +
                             r.episodes[4].steps + r.episodes[5].steps + r.episodes[6].steps + r.episodes[7].steps);
}

TEST(Rollout, FailedEpisodesCountTheCap) {
  const EvaluationScene scene = left_scene();
  RolloutConfig c;
  c.runs = 2;
  c.max_steps = 50;  // too short to cross the maze
  OraclePolicy oracle(MazeLayout::builtin("large"), {3.0, 10.0}, 6);
  const auto r = run_rollouts(scene.environment, scene.scorer, kLengthAndSuccess, oracle,
                              scene.starts("random", Dataset(), 3, 0), c);
  int failed = 0;
  for (const auto& e : r.episodes)
    if (e.metrics[1] == 0.0) {
      ++failed;
      EXPECT_EQ(e.metrics[0], 50.0);
      EXPECT_EQ(e.steps, 50);
    }
  EXPECT_GT(failed, 0);
  EXPECT_LT(r.summary.metrics[1].mean, 1.0);
}

TEST(Rollout, SameSeedSameEpisodesWhateverTheBatchSize) {
  const EvaluationScene scene = left_scene();
  const auto starts = scene.starts("random", Dataset(), 5, 4);
  RolloutConfig c;
  c.runs = 3;
  c.seed = 4;
  OraclePolicy batched(MazeLayout::builtin("large"), {3.0, 10.0}, 7), one(MazeLayout::builtin("large"), {3.0, 10.0}, 1);
  const auto a = run_rollouts(scene.environment, scene.scorer, kLengthAndSuccess, batched, starts, c);
  const auto b = run_rollouts(scene.environment, scene.scorer, kLengthAndSuccess, one, starts, c);
  ASSERT_EQ(a.episodes.size(), 15u);
  for (size_t k = 0; k < a.episodes.size(); ++k) {
    EXPECT_EQ(a.episodes[k].steps, b.episodes[k].steps) << k;
    EXPECT_EQ(a.episodes[k].observations, b.episodes[k].observations) << k;
  }
}

// Stepping the batch's environments on several threads changes nothing in the episodes.
TEST(Rollout, SameEpisodesWhateverTheEnvironmentThreads) {
  const EvaluationScene scene = left_scene();
  const auto starts = scene.starts("random", Dataset(), 5, 9);
  RolloutConfig c;
  c.runs = 2;
  c.seed = 9;
  OraclePolicy a_policy(MazeLayout::builtin("large"), {3.0, 10.0}, 10), b_policy(MazeLayout::builtin("large"), {3.0, 10.0}, 10);
  const auto a = run_rollouts(scene.environment, scene.scorer, kLengthAndSuccess, a_policy, starts, c);
  c.env_threads = 3;
  const auto b = run_rollouts(scene.environment, scene.scorer, kLengthAndSuccess, b_policy, starts, c);
  ASSERT_EQ(a.episodes.size(), 10u);
  EXPECT_EQ(a.env_steps, b.env_steps);
  for (size_t k = 0; k < a.episodes.size(); ++k) {
    EXPECT_EQ(a.episodes[k].steps, b.episodes[k].steps) << k;
    EXPECT_EQ(a.episodes[k].metrics, b.episodes[k].metrics) << k;
    EXPECT_EQ(a.episodes[k].observations, b.episodes[k].observations) << k;
  }
}

TEST(Rollout, RefusesStartsOfTheWrongSize) {
  const EvaluationScene scene = left_scene();
  OraclePolicy oracle(MazeLayout::builtin("large"), {3.0, 10.0}, 2);
  try {
    run_rollouts(scene.environment, scene.scorer, kLengthAndSuccess, oracle, {{1.0, 1.0}}, RolloutConfig());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("start state has 2 values, the environment takes 4"), std::string::npos)
        << e.what();
  }
}

}  // namespace fist

namespace fist {

TEST(Rollout, RecordedEpisodesBecomeADatasetEndingAsTheyEnded) {
  const EvaluationScene scene = left_scene();
  RolloutConfig c;
  c.runs = 2;
  c.max_steps = 150;  // some starts are reached within it, others are cut
  OraclePolicy oracle(MazeLayout::builtin("large"), {3.0, 10.0}, 12);
  const auto r = run_rollouts(scene.environment, scene.scorer, kLengthAndSuccess, oracle,
                              scene.starts("random", Dataset(), 6, 1), c);
  const Dataset d = rollouts_dataset(r);
  d.validate("rollouts");
  const auto episodes = split_episodes(d);
  ASSERT_EQ(episodes.size(), r.episodes.size());
  int reached = 0, cut = 0;
  for (size_t k = 0; k < episodes.size(); ++k) {
    const EpisodeRecord& e = r.episodes[k];
    ASSERT_EQ(episodes[k].length(), e.steps);
    const int64_t last = episodes[k].end - 1;
    EXPECT_EQ(d.terminals[static_cast<size_t>(last)], e.metrics[1] == 1.0 ? 1 : 0);
    EXPECT_EQ(d.timeouts[static_cast<size_t>(last)], e.metrics[1] == 1.0 ? 0 : 1);
    (e.metrics[1] == 1.0 ? reached : cut)++;
    EXPECT_EQ(d.infos.at("start").at(last, 0), e.start);
    EXPECT_EQ(d.infos.at("run").at(last, 0), e.run);
    // Row t: observation t and the action taken in it, exactly as recorded.
    for (int t = 0; t < e.steps; ++t) {
      for (int j = 0; j < 4; ++j) EXPECT_EQ(d.observations.at(episodes[k].begin + t, j), e.observations[4 * t + j]);
      for (int j = 0; j < 2; ++j) EXPECT_EQ(d.actions.at(episodes[k].begin + t, j), e.actions[2 * t + j]);
    }
  }
  EXPECT_GT(reached, 0);
  EXPECT_GT(cut, 0);
}

TEST(Rollout, UnrecordedEpisodesAreNoDataset) {
  const EvaluationScene scene = left_scene();
  RolloutConfig c;
  c.runs = 1;
  c.max_steps = 5;
  c.record_observations = false;
  OraclePolicy oracle(MazeLayout::builtin("large"), {3.0, 10.0}, 1);
  const auto r = run_rollouts(scene.environment, scene.scorer, kLengthAndSuccess, oracle,
                              scene.starts("random", Dataset(), 1, 0), c);
  EXPECT_THROW(rollouts_dataset(r), Error);
}

}  // namespace fist

namespace fist {
namespace {

// A policy of other sizes than the environment's; acting would read and write past the arrays.
class SizedPolicy final : public BatchPolicy {
 public:
  SizedPolicy(int64_t observation, int64_t action) : observation_(observation), action_(action) {}
  int64_t max_batch() const override { return 1; }
  int64_t observation_size() const override { return observation_; }
  int64_t action_size() const override { return action_; }
  void reset(int64_t, uint64_t) override {}
  void act_batch(int64_t, const double*, double*) override { ADD_FAILURE() << "a policy that does not fit acted"; }

 private:
  int64_t observation_, action_;
};

}  // namespace

TEST(Rollout, APolicyOfOtherSizesThanTheEnvironmentsIsRefusedBeforeTheFirstStep) {
  const EvaluationScene scene = left_scene();
  const auto starts = scene.starts("random", Dataset(), 1, 0);
  for (const auto& [observation, action, expected] :
       {std::tuple<int64_t, int64_t, const char*>{6, 2, "observations of 6 values and actions of 2"},
        {4, 8, "observations of 4 values and actions of 8"}}) {
    SizedPolicy policy(observation, action);
    expect_error([&] { run_rollouts(scene.environment, scene.scorer, kLengthAndSuccess, policy, starts, {}); },
                 {"the policy does not fit the environment", expected, "observations of 4 values and actions of 2"});
  }
}

}  // namespace fist
