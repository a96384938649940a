#include "fist/training/distance_trainer.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "fist/common/error.h"
#include "fist/common/test_support.h"
#include "fist/tasks/pointmaze/maze_data.h"
#include "fist/training/batches.h"
#include "fist/models/torch_setup.h"
#include "fist/training/window_sampler.h"

namespace fist {
namespace {

namespace fs = std::filesystem;

std::string fresh_dir(const std::string& name) {
  return test_path("distance_trainer_" + name);
}

const Dataset& maze_data() {
  static const Dataset data = [] {
    MazeDataConfig c;
    c.transitions = 20000;
    c.seed = 8;
    return generate_maze_data(MazeLayout::builtin("left-blocked"), c);
  }();
  return data;
}

const Dataset& maze_demos() {
  static const Dataset demos = [] {
    MazeDemoConfig c;
    c.count = 3;
    c.seed = 2;
    return generate_maze_demos(MazeLayout::builtin("large"), maze_region("left").target, c);
  }();
  return demos;
}

DistanceTrainingConfig small_config() {
  DistanceTrainingConfig c;
  c.model.hidden_dim = 64;
  c.batch_size = 128;
  c.steps = 20;
  c.checkpoint_every = 5;
  c.log_every = 4;
  c.seed = 4;
  c.progress = false;
  return c;
}

void expect_same_parameters(const torch::nn::Module& a, const torch::nn::Module& b) {
  const auto pa = a.named_parameters(), pb = b.named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& item : pa) EXPECT_TRUE(torch::equal(item.value(), pb[item.key()])) << item.key();
}

TEST(DistanceTrainer, TrainingRaisesTopOneAccuracy) {
  auto config = small_config();
  config.steps = 800;
  config.log_every = 50;
  config.checkpoint_every = 1000;
  const std::string dir = fresh_dir("top1");
  // A fixed evaluation batch from other data than the training set.
  MazeDataConfig dc;
  dc.transitions = 5000;
  dc.seed = 99;
  const Dataset held_out = generate_maze_data(MazeLayout::builtin("left-blocked"), dc);
  const DistancePairSampler pairs(held_out, split_episodes(held_out));
  Rng rng(3);
  const DistanceBatch eval = sample_distance_batch(pairs, rng, 128);

  seed_torch(config.seed);
  config.model.state_dim = 4;
  DistanceModel untrained(config.model);
  const double before = distance_top1(untrained, eval);
  const auto result = train_distance(maze_data(), nullptr, config, dir);
  auto trained = load_distance_model(result.model_path);
  const double after = distance_top1(trained, eval);
  EXPECT_GT(after, before + 0.2) << "before " << before << ", after " << after;
  EXPECT_GT(after, 0.5) << "before " << before << ", after " << after;
  EXPECT_GT(result.final_metrics.at("top1"), 0.5);
  EXPECT_TRUE(result.final_metrics.count("infonce"));
}

TEST(DistanceTrainer, ResumesExactlyCachesAndFinetunesWithDemos) {
  const auto config = small_config();
  const std::string straight = fresh_dir("straight"), resumed = fresh_dir("resumed"), ft = fresh_dir("finetune");
  const auto a = train_distance(maze_data(), nullptr, config, straight);
  TrainingHooks kill;
  kill.stop_after_step = 12;
  EXPECT_EQ(train_distance(maze_data(), nullptr, config, resumed, "", kill).steps, 12);
  const auto b = train_distance(maze_data(), nullptr, config, resumed);
  EXPECT_FALSE(b.from_cache);
  expect_same_parameters(*load_distance_model(a.model_path), *load_distance_model(b.model_path));
  EXPECT_EQ(a.final_metrics, b.final_metrics);
  EXPECT_TRUE(train_distance(maze_data(), nullptr, config, straight).from_cache);
  auto changed = config;
  changed.demo_fraction = 0.25;  // changes nothing without demos, but the recorded config differs
  expect_error([&] { train_distance(maze_data(), nullptr, changed, straight); },
               {straight, "different settings", "demo_fraction", "0.25 now"});

  // Fine-tuning with demo pairs mixed in starts from the pretrained weights and moves them.
  auto ft_config = config;
  ft_config.steps = 5;
  const auto tuned = train_distance(maze_data(), &maze_demos(), ft_config, ft, a.model_path);
  EXPECT_EQ(tuned.steps, 5);
  const auto pre = load_distance_model(a.model_path), post = load_distance_model(tuned.model_path);
  EXPECT_FALSE(torch::equal(pre->bilinear, post->bilinear));
  EXPECT_TRUE(train_distance(maze_data(), &maze_demos(), ft_config, ft, a.model_path).from_cache);
  // Other demos are other inputs.
  Dataset other = maze_demos();
  other.observations.at(3, 0) += 0.01;
  expect_error([&] { train_distance(maze_data(), &other, ft_config, ft, a.model_path); },
               {ft, "different settings", "inputs.demo_fingerprint"});
}

TEST(DistanceTrainer, NonFiniteLossStopsWithTheStep) {
  auto config = small_config();
  const std::string dir = fresh_dir("nan");
  TrainingHooks hooks;
  hooks.nan_at_step = 9;
  try {
    train_distance(maze_data(), nullptr, config, dir, "", hooks);
    FAIL() << "expected a NaN stop";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("step 9"), std::string::npos) << m;
    EXPECT_NE(m.find("infonce"), std::string::npos) << m;
  }
  EXPECT_TRUE(fs::exists(fs::path(dir) / "checkpoint.pt"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "model.pt"));
  expect_error([&] { load_distance_model(dir + "/checkpoint.pt"); },  // not a model file
               {dir + "/checkpoint.pt", "holds a fist_checkpoint", "expected a distance_model"});
}

}  // namespace
}  // namespace fist
