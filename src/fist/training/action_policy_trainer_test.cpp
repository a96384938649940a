#include "fist/training/action_policy_trainer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "fist/agents/action_agent.h"
#include "fist/agents/export_networks.h"
#include "fist/common/test_support.h"
#include "fist/tasks/pointmaze/maze_data.h"
#include "fist/envs/maze_layout.h"

namespace fist {
namespace {

Dataset small_maze_data() {
  MazeDataConfig c;
  c.transitions = 20000;
  c.seed = 3;
  return generate_maze_data(MazeLayout::builtin("umaze"), c);
}

}  // namespace

// BC learns the noisy controller's actions: the likelihood rises, a rerun is cached, and the
// exported agent acts with the torch model's mean.
TEST(ActionPolicyTrainer, LikelihoodRisesAndTheAgentActsWithTheMean) {
  const Dataset data = small_maze_data();
  ActionTrainingConfig c;
  c.steps = 150;
  c.batch_size = 256;
  c.log_every = 10;
  c.progress = false;
  const std::string dir = test_path("bc_train");
  const TrainingResult first = train_action_policy(data, c, dir);
  EXPECT_FALSE(first.from_cache);
  ASSERT_TRUE(first.final_metrics.count("nll"));
  std::ifstream log(dir + "/log.jsonl");
  std::string first_line;
  std::getline(log, first_line);
  const double first_nll = nlohmann::json::parse(first_line).at("nll").get<double>();
  EXPECT_LT(first.final_metrics.at("nll"), first_nll - 0.5) << "first interval " << first_nll;
  EXPECT_TRUE(train_action_policy(data, c, dir).from_cache);

  auto model = load_action_policy(first.model_path);
  ActionAgentOptions mean;
  mean.sample = false;
  ActionAgent agent(export_action_policy(*model), 4, 2, nullptr, 3, mean);
  const auto states = torch::tensor({1.0, 1.0, 0.0, 0.0, 2.0, 1.2, 0.5, -0.5, 3.0, 3.0, 0.0, 1.0}, torch::kFloat32)
                          .reshape({3, 4});
  const auto expected = model->forward(states).mu.contiguous();
  std::vector<double> obs(12), actions(6);
  for (int i = 0; i < 12; ++i) obs[static_cast<size_t>(i)] = states.view(-1)[i].item<double>();
  agent.act_batch(3, obs.data(), actions.data());
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(actions[static_cast<size_t>(i)], expected.view(-1)[i].item<double>(), 1e-4);
  std::filesystem::remove_all(dir);
}

TEST(ActionPolicyTrainer, GoalConditionedModelNeedsGoals) {
  ActionPolicyConfig c;
  c.goal_conditioned = true;
  ActionPolicy policy(c);
  expect_error([&] { policy->forward(torch::zeros({2, 4})); }, {"action policy", "goal-conditioned", "goals"});
  EXPECT_EQ(policy->forward(torch::zeros({2, 4}), torch::zeros({2, 4})).mu.sizes(), (std::vector<int64_t>{2, 2}));
}

}  // namespace fist
