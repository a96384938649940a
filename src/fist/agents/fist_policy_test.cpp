#include "fist/agents/pooled_demos.h"
#include "fist/runtime/fist_policy.h"

#include <gtest/gtest.h>

#include "fist/agents/export_networks.h"
#include "fist/common/error.h"
#include "fist/common/test_support.h"
#include "fist/models/torch_setup.h"

namespace fist {
namespace {

// A skill model with BatchNorm statistics that are not the identity, in eval mode.
SkillModel trained_looking_model() {
  seed_torch(5);
  auto model = SkillModel(SkillModelConfig::maze(4, 2));
  model->train();
  torch::NoGradGuard no_grad;
  for (int k = 0; k < 5; ++k) {  // a few forward passes in train mode move the running stats
    SkillBatch b{torch::randn({64, 11, 4}) * 3 + 1, torch::randn({64, 10, 2})};
    model->forward(b);
  }
  model->eval();
  return model;
}

Dataset line_demos() {
  // Two demos along x: 0..9 (10 states) and 100..104 (5 states).
  Dataset d;
  d.observations = Array2D(15, 4);
  d.actions = Array2D(15, 2);
  d.rewards.assign(15, 0);
  d.terminals.assign(15, 0);
  d.timeouts.assign(15, 0);
  for (int t = 0; t < 10; ++t) d.observations.at(t, 0) = t;
  for (int t = 0; t < 5; ++t) d.observations.at(10 + t, 0) = 100 + t;
  d.terminals[9] = d.terminals[14] = 1;
  return d;
}

}  // namespace

TEST(ExportNetworks, DenseNetworksMatchTorchInEvalMode) {
  set_torch_threads(1);
  auto model = trained_looking_model();
  auto distance = DistanceModel(DistanceModelConfig::for_state_dim(4));
  const FistNetworks nets = export_fist_networks(*model, distance.get());
  torch::NoGradGuard no_grad;
  const auto s = torch::randn({7, 4}) * 2, g = torch::randn({7, 4}) * 2, z = torch::randn({7, 10});
  auto compare = [](const DenseNetwork& net, const torch::Tensor& in, const torch::Tensor& expected) {
    std::vector<float> out(static_cast<size_t>(expected.numel())), scratch(static_cast<size_t>(net.scratch_floats(in.size(0))));
    const auto x = in.contiguous();
    net.forward(x.data_ptr<float>(), in.size(0), out.data(), scratch.data());
    const auto got = torch::from_blob(out.data(), expected.sizes(), torch::kFloat32);
    EXPECT_TRUE(torch::allclose(got, expected, 1e-4, 1e-4)) << (got - expected).abs().max().item<float>();
  };
  compare(nets.decoder, torch::cat({s, z}, 1), model->decoder->forward(s, z));
  const auto q = model->inverse->forward(s, g);
  compare(nets.inverse, torch::cat({s, g}, 1), torch::cat({q.mu, q.log_sigma}, 1));
  compare(nets.distance_encoder, s, distance->embed(s));
}

TEST(FistPolicy, LookAheadPicksTheNearestDemoStateAndClampsAtTheDemoEnd) {
  auto model = trained_looking_model();
  const Dataset demos = line_demos();
  FistPolicyOptions o;
  o.distance = LookupDistance::Euclidean;
  o.horizon = 3;
  FistPolicy policy(export_fist_networks(*model, nullptr), pooled_demos(demos), o);
  EXPECT_EQ(policy.demo_state_count(), 15);
  const double near_four[4] = {4.2, 0.0, 0.0, 0.0};
  const int64_t i = policy.nearest_demo_state(near_four);
  EXPECT_EQ(i, 4);
  EXPECT_EQ(policy.lookahead_index(i), 7);  // 3 steps later in the same demo
  EXPECT_EQ(policy.lookahead_index(8), 9);  // clamped at the first demo's last state
  const double near_103[4] = {102.6, 0.0, 0.0, 0.0};
  const int64_t j = policy.nearest_demo_state(near_103);
  EXPECT_EQ(j, 13);
  EXPECT_EQ(policy.lookahead_index(j), 14);  // never crosses into another demo
  EXPECT_EQ(policy.lookahead_index(10), 13);
}

TEST(FistPolicy, LearnedLookupUsesTheEmbedding) {
  auto model = trained_looking_model();
  auto distance = DistanceModel(DistanceModelConfig::for_state_dim(4));
  const Dataset demos = line_demos();
  FistPolicyOptions o;
  FistPolicy policy(export_fist_networks(*model, distance.get()), pooled_demos(demos), o);
  // The nearest pooled state under ||h(s) - h(s')||^2, computed with torch.
  torch::NoGradGuard no_grad;
  const double obs[4] = {50.0, 1.0, 0.5, -0.5};
  const auto q = distance->embed(torch::tensor({50.f, 1.f, 0.5f, -0.5f}).unsqueeze(0));
  const auto pool = torch::from_blob(const_cast<float*>(policy.demo_state(0)), {15, 4}, torch::kFloat32);
  const int64_t expected = (distance->embed(pool) - q).pow(2).sum(1).argmin().item<int64_t>();
  EXPECT_EQ(policy.nearest_demo_state(obs), expected);
}

TEST(FistPolicy, SameSeedSameActionsAndReselectionInterval) {
  auto model = trained_looking_model();
  const Dataset demos = line_demos();
  FistPolicyOptions o;
  o.distance = LookupDistance::Euclidean;
  o.reselect_every = 5;
  o.max_batch = 2;
  FistPolicy a(export_fist_networks(*model, nullptr), pooled_demos(demos), o);
  a.reset(0, 7);
  a.reset(1, 7);
  const double obs[8] = {1, 0, 0, 0, 1, 0, 0, 0};
  double act[4];
  a.act_batch(2, obs, act);
  EXPECT_EQ(act[0], act[2]);  // same seed, same state: same action in both slots
  EXPECT_EQ(act[1], act[3]);
  // Within the interval z is kept: the same state gives the same action.
  double again[4];
  a.act_batch(2, obs, again);
  EXPECT_EQ(again[0], act[0]);
  expect_error([&] { a.act_batch(3, obs, act); }, {"FIST policy", "batch of 3", "1..2"});
  // With mean z the action does not depend on the seed.
  o.sample_z = false;
  o.max_batch = 1;
  FistPolicy m(export_fist_networks(*model, nullptr), pooled_demos(demos), o);
  double m1[2], m2[2];
  m.reset(1);
  m.act(obs, m1);
  m.reset(2);
  m.act(obs, m2);
  EXPECT_EQ(m1[0], m2[0]);
}

}  // namespace fist

#include "fist/tasks/pointmaze/maze_data.h"
#include "fist/tasks/pointmaze/point_maze.h"
#include "fist/training/batches.h"
#include "fist/training/training_config.h"
#include "fist/training/window_sampler.h"

namespace fist {

// With the look-ahead target given by the oracle (the paper's FIST-oracle setting), a skill model
// trained briefly on U-maze data drives the point around the U to the goal.
TEST(FistPolicy, ReachesTheGoalOfATinyMazeWithOracleTargets) {
  set_torch_threads(1);
  seed_torch(0);
  const auto layout = MazeLayout::builtin("umaze");
  MazeDataConfig dc;
  dc.transitions = 60000;
  dc.seed = 2;
  const Dataset data = generate_maze_data(layout, dc);
  WindowSampler sampler(data, split_episodes(data));
  auto config = SkillModelConfig::maze(4, 2);
  config.decoder_hidden = config.inverse_hidden = 64;
  config.encoder_hidden = config.encoder_step_width = 64;
  config.decoder_blocks = 2;
  config.inverse_blocks = 2;
  auto model = SkillModel(config);
  torch::optim::Adam opt(model->parameters(), torch::optim::AdamOptions(1e-3));
  Rng rng(1);
  for (int step = 0; step < 800; ++step) {
    const auto batch = sample_skill_batch(sampler, rng, 256);
    auto losses = model->loss(batch);
    opt.zero_grad();
    losses.total.backward();
    opt.step();
  }
  model->eval();
  Dataset no_demos = data;  // the pool is unused with oracle targets, but the policy needs one
  FistPolicyOptions o;
  o.distance = LookupDistance::Euclidean;
  o.sample_z = false;
  FistPolicy policy(export_fist_networks(*model, nullptr), pooled_demos(no_demos, {{0, 100}}), o);
  OracleLookahead oracle(layout);
  PointMaze env(layout);
  const std::array<double, 2> goal{3.0, 1.0};
  int reached = 0;
  for (int trial = 0; trial < 3; ++trial) {
    env.reset_to(1.0 + 0.05 * trial, 1.0);
    env.set_target(goal[0], goal[1]);
    policy.reset(trial);
    double obs[4], target[4], action[2];
    for (int t = 0; t < 600 && !env.success(); ++t) {
      env.observation(obs);
      oracle.predict(obs, goal, 10, target);
      policy.act_batch_with_targets(1, obs, target, action);
      env.step(action);
    }
    reached += env.success() ? 1 : 0;
  }
  EXPECT_EQ(reached, 3);
}

}  // namespace fist

namespace fist {

// Half-precision weights: half the bytes, outputs within the rounding of the weights, and a policy
// built with them acts almost as the float one does.
TEST(ExportNetworks, HalfPrecisionWeightsStayCloseToFloat) {
  set_torch_threads(1);
  auto model = trained_looking_model();
  FistNetworks nets = export_fist_networks(*model, nullptr);
  DenseNetwork half = nets.inverse;
  half.use_half_precision_weights();
  EXPECT_TRUE(half.half_precision_weights());
  EXPECT_LT(half.parameter_bytes(), nets.inverse.parameter_bytes() * 6 / 10);
  std::vector<float> x(8), y_float(20), y_half(20), scratch(static_cast<size_t>(half.scratch_floats(1)));
  for (int i = 0; i < 8; ++i) x[static_cast<size_t>(i)] = 0.3f * static_cast<float>(i) - 1.f;
  nets.inverse.forward(x.data(), 1, y_float.data(), scratch.data());
  half.forward(x.data(), 1, y_half.data(), scratch.data());
  double worst = 0, scale = 0;
  for (int i = 0; i < 20; ++i) {
    worst = std::max(worst, std::fabs(double(y_float[i]) - y_half[i]));
    scale = std::max(scale, std::fabs(double(y_float[i])));
  }
  EXPECT_GT(worst, 0.0);  // the weights really changed
  EXPECT_LT(worst, 1e-2 * std::max(1.0, scale));
  expect_error([&] { half.add_layer(20, 2, std::vector<float>(40, 0.f).data(), nullptr, Activation::None); },
               {"dense network", "before switching to half-precision"});
}

}  // namespace fist

namespace fist {

// With inverse_goal_dims, the inverse model reads only the target's leading coordinates: the
// exported policy feeds it the same, and the rest of the target changes nothing.
TEST(FistPolicy, InverseGoalDimsReadOnlyTheTargetsLeadingCoordinates) {
  set_torch_threads(1);
  seed_torch(3);
  SkillModelConfig c = SkillModelConfig::maze(4, 2);
  c.inverse_goal_dims = 2;
  auto model = SkillModel(c);
  model->eval();
  torch::NoGradGuard no_grad;
  const auto s = torch::randn({5, 4}), g = torch::randn({5, 4});
  auto g_other = g.clone();
  g_other.narrow(1, 2, 2).add_(7.0);
  const auto q = model->inverse->forward(s, g), q_other = model->inverse->forward(s, g_other);
  EXPECT_TRUE(torch::equal(q.mu, q_other.mu));
  EXPECT_EQ(model->inverse->mlp->parameters().front().size(1), 4 + 2);

  const FistNetworks nets = export_fist_networks(*model, nullptr);
  EXPECT_EQ(nets.goal_dim, 2);
  EXPECT_EQ(nets.inverse.input_dim(), 6);
  FistPolicyOptions o;
  o.distance = LookupDistance::Euclidean;
  o.sample_z = false;
  FistPolicy policy(nets, pooled_demos(line_demos()), o);
  FistPolicy other(nets, pooled_demos(line_demos()), o);
  const double obs[4] = {1, 0.5, -0.2, 0.3}, target[4] = {3, -1, 0, 0}, target_other[4] = {3, -1, 5, -5};
  double a[2], b[2];
  policy.act_batch_with_targets(1, obs, target, a);
  other.act_batch_with_targets(1, obs, target_other, b);
  EXPECT_EQ(a[0], b[0]);
  EXPECT_EQ(a[1], b[1]);
  // The decoder's action under the inverse model's mean for (s, first two target coordinates).
  const auto st = torch::tensor({1.f, 0.5f, -0.2f, 0.3f}).view({1, 4}), gt = torch::tensor({3.f, -1.f, 0.f, 0.f}).view({1, 4});
  const auto expected = model->decoder->forward(st, model->inverse->forward(st, gt).mu);
  EXPECT_NEAR(a[0], expected[0][0].item<float>(), 1e-4);
  EXPECT_NEAR(a[1], expected[0][1].item<float>(), 1e-4);

  SkillModelConfig bad = SkillModelConfig::maze(4, 2);
  bad.inverse_goal_dims = 5;
  expect_error([&] { bad.validate(); }, {"inverse_goal_dims", "0..4"});
}

// With inverse_goal_relative, the inverse model reads the target's offset from the state: the
// exported policy feeds the same offset (its action is the torch model's), and the offset, not the
// target, decides the inverse model's output for a given state.
TEST(FistPolicy, RelativeGoalsFeedTheTargetsOffsetFromTheState) {
  set_torch_threads(1);
  seed_torch(4);
  SkillModelConfig c = SkillModelConfig::maze(4, 2);
  c.inverse_goal_dims = 2;
  c.inverse_goal_relative = true;
  auto model = SkillModel(c);
  model->eval();
  torch::NoGradGuard no_grad;
  const auto s = torch::randn({5, 4}), g = torch::randn({5, 4});
  // Against a model of the same weights reading absolute targets: it gives the same output when
  // handed the offset as its target.
  SkillModelConfig absolute_config = c;
  absolute_config.inverse_goal_relative = false;
  auto absolute = SkillModel(absolute_config);
  absolute->eval();
  const auto params = model->named_parameters();
  for (auto& p : absolute->named_parameters()) p.value().copy_(params[p.key()]);
  const auto offset = torch::cat({g.narrow(1, 0, 2) - s.narrow(1, 0, 2), g.narrow(1, 2, 2)}, 1);
  EXPECT_TRUE(torch::allclose(model->inverse->forward(s, g).mu, absolute->inverse->forward(s, offset).mu));
  EXPECT_FALSE(torch::allclose(model->inverse->forward(s, g).mu, absolute->inverse->forward(s, g).mu));

  const FistNetworks nets = export_fist_networks(*model, nullptr);
  EXPECT_TRUE(nets.goal_relative);
  FistPolicyOptions o;
  o.distance = LookupDistance::Euclidean;
  o.sample_z = false;
  FistPolicy policy(nets, pooled_demos(line_demos()), o);
  const double obs[4] = {1, 0.5, -0.2, 0.3}, target[4] = {3, -1, 0, 0};
  double a[2];
  policy.act_batch_with_targets(1, obs, target, a);
  const auto st = torch::tensor({1.f, 0.5f, -0.2f, 0.3f}).view({1, 4}), gt = torch::tensor({3.f, -1.f, 0.f, 0.f}).view({1, 4});
  const auto expected = model->decoder->forward(st, model->inverse->forward(st, gt).mu);
  EXPECT_NEAR(a[0], expected[0][0].item<float>(), 1e-4);
  EXPECT_NEAR(a[1], expected[0][1].item<float>(), 1e-4);
  // The setting round-trips through a model's saved config.
  SkillTrainingConfig t;
  t.model = c;
  EXPECT_TRUE(skill_training_config_from_json(to_json(t), "c.json").model.inverse_goal_relative);
}

// With hidden_state_dims over the position and relative targets, the skills are the same anywhere:
// moving the state and its target by one offset changes neither the torch model's outputs nor the
// exported policy's action, while the position's other coordinates still matter.
TEST(FistPolicy, HiddenPositionMakesTheSkillsTheSameAnywhere) {
  set_torch_threads(1);
  seed_torch(5);
  SkillModelConfig c = SkillModelConfig::maze(4, 2);
  c.inverse_goal_dims = 2;
  c.inverse_goal_relative = true;
  c.hidden_state_dims = 2;
  c.with_state_prior = true;
  auto model = SkillModel(c);
  model->eval();
  torch::NoGradGuard no_grad;
  const auto s = torch::randn({5, 4}), g = torch::randn({5, 4}), z = torch::randn({5, c.latent_dim});
  const auto shift = torch::tensor({3.f, -2.f, 0.f, 0.f}).view({1, 4});
  EXPECT_TRUE(torch::allclose(model->inverse->forward(s, g).mu, model->inverse->forward(s + shift, g + shift).mu));
  EXPECT_TRUE(torch::allclose(model->decoder->forward(s, z), model->decoder->forward(s + shift, z)));
  EXPECT_TRUE(torch::allclose(model->state_prior->forward(s).mu, model->state_prior->forward(s + shift).mu));
  const auto other = torch::tensor({0.f, 0.f, 1.f, 0.f}).view({1, 4});
  EXPECT_FALSE(torch::allclose(model->decoder->forward(s, z), model->decoder->forward(s + other, z)));

  const FistNetworks nets = export_fist_networks(*model, nullptr);
  EXPECT_EQ(nets.hidden_state_dims, 2);
  FistPolicyOptions o;
  o.distance = LookupDistance::Euclidean;
  o.sample_z = false;
  FistPolicy here(nets, pooled_demos(line_demos()), o);
  FistPolicy there(nets, pooled_demos(line_demos()), o);
  const double obs[4] = {1, 0.5, -0.2, 0.3}, target[4] = {3, -1, 0, 0};
  const double obs_moved[4] = {4, -1.5, -0.2, 0.3}, target_moved[4] = {6, -3, 0, 0};
  double a[2], b[2];
  here.act_batch_with_targets(1, obs, target, a);
  there.act_batch_with_targets(1, obs_moved, target_moved, b);
  EXPECT_NEAR(a[0], b[0], 1e-5);
  EXPECT_NEAR(a[1], b[1], 1e-5);
  const auto st = torch::tensor({1.f, 0.5f, -0.2f, 0.3f}).view({1, 4}), gt = torch::tensor({3.f, -1.f, 0.f, 0.f}).view({1, 4});
  const auto expected = model->decoder->forward(st, model->inverse->forward(st, gt).mu);
  EXPECT_NEAR(a[0], expected[0][0].item<float>(), 1e-4);
  EXPECT_NEAR(a[1], expected[0][1].item<float>(), 1e-4);

  SkillModelConfig bad = SkillModelConfig::maze(4, 2);
  bad.hidden_state_dims = 4;
  expect_error([&] { bad.validate(); }, {"hidden_state_dims", "0..3"});
}

}  // namespace fist
