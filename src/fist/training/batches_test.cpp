#include "fist/training/batches.h"

#include <gtest/gtest.h>

namespace fist {
namespace {

Dataset counting_dataset(int64_t rows, int64_t episode_length) {
  Dataset data;
  data.observations = Array2D(rows, 4);
  data.actions = Array2D(rows, 2);
  data.rewards.assign(static_cast<size_t>(rows), 0.0);
  data.terminals.assign(static_cast<size_t>(rows), 0);
  data.timeouts.assign(static_cast<size_t>(rows), 0);
  for (int64_t t = 0; t < rows; ++t) {
    for (int j = 0; j < 4; ++j) data.observations.at(t, j) = static_cast<double>(10 * t + j);
    for (int j = 0; j < 2; ++j) data.actions.at(t, j) = -static_cast<double>(10 * t + j);
    if ((t + 1) % episode_length == 0) data.timeouts[static_cast<size_t>(t)] = 1;
  }
  return data;
}

TEST(Batches, SkillBatchTensorsHoldTheSampledWindows) {
  const Dataset data = counting_dataset(300, 50);
  const WindowSampler sampler(data, split_episodes(data), {10, WindowSampling::UniformWindow});
  Rng rng(1);
  std::vector<int64_t> starts;
  const auto batch = sample_skill_batch(sampler, rng, 32, &starts);
  ASSERT_EQ(batch.states.sizes(), torch::IntArrayRef({32, 11, 4}));
  ASSERT_EQ(batch.actions.sizes(), torch::IntArrayRef({32, 10, 2}));
  EXPECT_EQ(batch.states.dtype(), torch::kFloat32);
  EXPECT_TRUE(batch.states.is_contiguous() && batch.actions.is_contiguous());
  ASSERT_EQ(starts.size(), 32u);
  for (int64_t b = 0; b < 32; ++b) {
    const auto expected_states =
        (torch::arange(starts[b], starts[b] + 11).unsqueeze(1) * 10 + torch::arange(4).unsqueeze(0)).to(torch::kFloat32);
    EXPECT_TRUE(torch::equal(batch.states[b], expected_states)) << b;
    const auto expected_actions =
        -(torch::arange(starts[b], starts[b] + 10).unsqueeze(1) * 10 + torch::arange(2).unsqueeze(0)).to(torch::kFloat32);
    EXPECT_TRUE(torch::equal(batch.actions[b], expected_actions)) << b;
  }
  // The same seed gives the same batch.
  Rng again(1);
  EXPECT_TRUE(torch::equal(sample_skill_batch(sampler, again, 32).states, batch.states));
}

TEST(Batches, WindowsInIndexOrderAndDistancePairs) {
  const Dataset data = counting_dataset(100, 25);
  const WindowSampler sampler(data, split_episodes(data), {10, WindowSampling::UniformWindow});
  const auto all = skill_batch_of_windows(sampler, 0, sampler.window_count());
  ASSERT_EQ(all.size(), 4 * 15);
  for (int64_t i = 0; i < all.size(); ++i)
    EXPECT_EQ(all.states[i][0][0].item<float>(), 10.0f * static_cast<float>(sampler.window_start(i)));

  const DistancePairSampler pairs(data, split_episodes(data), {10, WindowSampling::UniformWindow, PositiveOffset::Horizon});
  Rng rng(2);
  const auto batch = sample_distance_batch(pairs, rng, 16);
  ASSERT_EQ(batch.anchors.sizes(), torch::IntArrayRef({16, 4}));
  EXPECT_TRUE(torch::equal(batch.positives - batch.anchors, torch::full({16, 4}, 100.0f)));  // 10 rows later
}

}  // namespace
}  // namespace fist
