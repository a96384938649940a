#include "fist/models/distance_model.h"

#include <gtest/gtest.h>

#include "fist/common/rng.h"
#include "fist/training/batches.h"
#include "fist/models/skill_model.h"
#include "fist/models/torch_setup.h"
#include "fist/training/window_sampler.h"

namespace fist {
namespace {

TEST(DistanceModel, ShapesParametersAndInit) {
  set_torch_threads(1);
  seed_torch(0);
  DistanceModel model(DistanceModelConfig::for_state_dim(4));
  EXPECT_EQ(model->embed(torch::randn({7, 4})).sizes(), torch::IntArrayRef({7, 32}));
  EXPECT_EQ(model->logits(torch::randn({5, 4}), torch::randn({5, 4})).sizes(), torch::IntArrayRef({5, 5}));
  EXPECT_EQ(model->distance(torch::randn({6, 4}), torch::randn({6, 4})).sizes(), torch::IntArrayRef({6}));
  // S -> 128 -> 128 -> 32 plus W 32x32.
  EXPECT_EQ(parameter_count(*model), (4 * 128 + 128) + (128 * 128 + 128) + (128 * 32 + 32) + 32 * 32);
  EXPECT_GE(model->bilinear.min().item<double>(), 0.0);
  EXPECT_LT(model->bilinear.max().item<double>(), 1.0);
  EXPECT_NEAR(model->bilinear.mean().item<double>(), 0.5, 0.05);
  for (const auto& layer : model->layers) EXPECT_EQ(layer->bias.abs().sum().item<double>(), 0.0);
}

TEST(DistanceModel, InfoNceIsCrossEntropyOfBilinearScores) {
  seed_torch(1);
  DistanceModel model(DistanceModelConfig::for_state_dim(3));
  const DistanceBatch batch{torch::randn({6, 3}), torch::randn({6, 3})};
  const auto logits = model->logits(batch.anchors, batch.positives);
  // Each row's max is subtracted.
  EXPECT_TRUE(torch::allclose(std::get<0>(logits.max(1)), torch::zeros({6})));
  const auto ha = model->embed(batch.anchors), hp = model->embed(batch.positives);
  const auto scores = ha.mm(model->bilinear).mm(hp.t());
  double expected = 0;
  for (int64_t i = 0; i < 6; ++i) {
    const auto row = scores[i];
    expected += -(row[i] - row.exp().sum().log()).item<double>();
  }
  EXPECT_NEAR(model->infonce_loss(batch).item<double>(), expected / 6, 1e-4);
}

TEST(DistanceModel, DistanceIsSquaredEuclideanOfEmbeddings) {
  seed_torch(2);
  DistanceModel model(DistanceModelConfig::for_state_dim(4));
  const auto a = torch::randn({5, 4}), b = torch::randn({5, 4});
  const auto expected = (model->embed(a) - model->embed(b)).pow(2).sum(1);
  EXPECT_TRUE(torch::allclose(model->distance(a, b), expected));
  EXPECT_TRUE(torch::allclose(model->distance(a, a), torch::zeros({5})));
  // The pool form agrees with the row form on its diagonal and is symmetric in its arguments.
  const auto pairwise = squared_distances(model->embed(a), model->embed(b));
  EXPECT_EQ(pairwise.sizes(), torch::IntArrayRef({5, 5}));
  EXPECT_TRUE(torch::allclose(pairwise.diagonal(), expected, 1e-4, 1e-4));
  EXPECT_TRUE(torch::allclose(squared_distances(model->embed(b), model->embed(a)), pairwise.t(), 1e-4, 1e-4));
}

// Points drifting across a 10 x 10 box at constant speed 0.01 in a random direction; the positive
// of s_t is s_t+10, 0.1 away in an unknown direction, while the other positives of a batch are
// typically more than a unit away.
Dataset drifting_points(int episodes, int length, uint64_t seed) {
  Dataset data;
  const int64_t rows = int64_t{episodes} * length;
  data.observations = Array2D(rows, 2);
  data.actions = Array2D(rows, 1);
  data.rewards.assign(static_cast<size_t>(rows), 0.0);
  data.terminals.assign(static_cast<size_t>(rows), 0);
  data.timeouts.assign(static_cast<size_t>(rows), 0);
  Rng rng(seed);
  int64_t t = 0;
  for (int e = 0; e < episodes; ++e) {
    double x = rng.uniform(0, 10), y = rng.uniform(0, 10);
    const double angle = rng.uniform(0, 2 * M_PI);
    for (int k = 0; k < length; ++k, ++t) {
      data.observations.at(t, 0) = x;
      data.observations.at(t, 1) = y;
      x += 0.01 * std::cos(angle);
      y += 0.01 * std::sin(angle);
    }
    data.timeouts[static_cast<size_t>(t - 1)] = 1;
  }
  return data;
}

double top1_accuracy(DistanceModel& model, const DistanceBatch& batch) {
  torch::NoGradGuard no_grad;
  const auto predicted = model->logits(batch.anchors, batch.positives).argmax(1);
  return predicted.eq(torch::arange(batch.anchors.size(0))).to(torch::kFloat64).mean().item<double>();
}

// 500 Adam steps of batch 128 (under a second). Scored on 8 fresh batches of 32 pairs: chance is
// 1/32, the Euclidean oracle gets ~0.95 (anchors from one episode share positives), trained
// models 0.85-0.93 over seeds; the bound is 0.75.
TEST(DistanceModel, ShortTrainingRanksTheTruePositiveFirst) {
  set_torch_threads(1);
  seed_torch(3);
  const Dataset data = drifting_points(400, 40, 4);
  const DistancePairSampler sampler(data, split_episodes(data), {10, WindowSampling::UniformWindow, PositiveOffset::Horizon});
  DistanceModel model(DistanceModelConfig::for_state_dim(2));
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(1e-3));
  Rng rng(5);
  std::vector<DistanceBatch> probes;
  for (int i = 0; i < 8; ++i) probes.push_back(sample_distance_batch(sampler, rng, 32));
  auto accuracy = [&] {
    double sum = 0;
    for (const auto& p : probes) sum += top1_accuracy(model, p);
    return sum / static_cast<double>(probes.size());
  };
  const double before = accuracy();
  for (int step = 0; step < 500; ++step) {
    const auto loss = model->infonce_loss(sample_distance_batch(sampler, rng, 128));
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
  }
  const double after = accuracy();
  std::printf("top-1 of 32: %.3f -> %.3f\n", before, after);
  EXPECT_GT(after, 0.75);
  // And the evaluation distance puts the positive nearer than another batch row's positive.
  torch::NoGradGuard no_grad;
  const auto probe = sample_distance_batch(sampler, rng, 256);
  const auto d_true = model->distance(probe.anchors, probe.positives);
  const auto d_other = model->distance(probe.anchors, probe.positives.roll(1, 0));
  EXPECT_GT(d_true.lt(d_other).to(torch::kFloat64).mean().item<double>(), 0.9);
}

}  // namespace
}  // namespace fist
