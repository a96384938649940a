#include "fist/models/skill_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fist/common/error.h"
#include "fist/common/rng.h"
#include "fist/common/test_support.h"
#include "fist/training/batches.h"
#include "fist/models/torch_setup.h"
#include "fist/training/window_sampler.h"

namespace fist {
namespace {

SkillBatch random_batch(int64_t batch, int64_t horizon, int64_t state_dim, int64_t action_dim) {
  return {torch::randn({batch, horizon + 1, state_dim}), torch::rand({batch, horizon, action_dim}) * 2 - 1};
}

TEST(SkillModel, ModuleOutputShapes) {
  set_torch_threads(1);
  seed_torch(0);
  for (const auto& config : {SkillModelConfig::maze(4, 2), SkillModelConfig::kitchen(60, 9)}) {
    SkillModelConfig c = config;
    c.with_state_prior = true;
    SkillModel model(c);
    const auto batch = random_batch(6, 10, c.state_dim, c.action_dim);
    const auto posterior = model->encoder->forward(batch.states, batch.actions);
    EXPECT_EQ(posterior.mu.sizes(), torch::IntArrayRef({6, 10}));
    EXPECT_EQ(posterior.log_sigma.sizes(), torch::IntArrayRef({6, 10}));
    const auto z = posterior.rsample();
    EXPECT_EQ(model->decoder->forward(batch.states.select(1, 0), z).sizes(), torch::IntArrayRef({6, c.action_dim}));
    EXPECT_EQ(model->decoder->decode_window(batch.states.narrow(1, 0, 10), z).sizes(),
              torch::IntArrayRef({6, 10, c.action_dim}));
    const auto inverse = model->inverse->forward(batch.states.select(1, 0), batch.states.select(1, 10));
    EXPECT_EQ(inverse.mu.sizes(), torch::IntArrayRef({6, 10}));
    EXPECT_EQ(model->state_prior->forward(batch.states.select(1, 0)).log_sigma.sizes(), torch::IntArrayRef({6, 10}));
    const auto out = model->forward(batch);
    EXPECT_EQ(out.reconstruction.sizes(), batch.actions.sizes());
    const auto losses = model->loss(batch);
    for (const auto* t : {&losses.total, &losses.rec, &losses.kl, &losses.inverse_prior, &losses.state_prior}) {
      ASSERT_TRUE(t->defined());
      EXPECT_EQ(t->dim(), 0);
      EXPECT_TRUE(std::isfinite(t->item<double>()));
    }
    EXPECT_EQ(losses.values().size(), 5u);
  }
}

TEST(SkillModel, RejectsMisshapenBatches) {
  SkillModel model(SkillModelConfig::maze(4, 2));
  expect_error([&] { model->forward({torch::zeros({2, 10, 4}), torch::zeros({2, 10, 2})}); },  // needs H+1 states
               {"states [2, 10, 4]", "must be [B, H+1, S]", "actions [2, 10, 2]"});
  expect_error([&] { model->forward({torch::zeros({2, 11, 5}), torch::zeros({2, 10, 2})}); },
               {"SkillBatch states", "last dim 4", "got [2, 11, 5]"});
  expect_error([&] { model->forward({torch::zeros({2, 11, 4}), torch::zeros({3, 10, 2})}); },
               {"states [2, 11, 4]", "actions [3, 10, 2]"});
  SkillModelConfig bad = SkillModelConfig::maze(4, 2);
  bad.latent_dim = 0;
  expect_error([&] { SkillModel{bad}; }, {"SkillModelConfig", "latent_dim must be >= 1, got 0"});
}

// Linear(i, o) has i*o + o parameters; a bias-free block linear 128*128 plus BatchNorm's 2*128.
TEST(SkillModel, MazePresetParameterCountsMatchHandCount) {
  SkillModel model(SkillModelConfig::maze(4, 2));
  const int64_t lstm = 4 * 128 * (128 + 128) + 2 * 4 * 128;  // weight_ih, weight_hh, bias_ih, bias_hh
  const int64_t encoder = (6 * 128 + 128) + lstm + (128 * 32 + 32) + (32 * 20 + 20);
  const int64_t block = 128 * 128 + 2 * 128;
  const int64_t decoder = (14 * 128 + 128) + 3 * block + (128 * 2 + 2);
  const int64_t inverse = (8 * 128 + 128) + 6 * block + (128 * 20 + 20);
  EXPECT_EQ(parameter_count(*model->encoder), 137780);  // counted by hand
  EXPECT_EQ(parameter_count(*model->encoder), encoder);
  EXPECT_EQ(parameter_count(*model->decoder), decoder);
  EXPECT_EQ(parameter_count(*model->inverse), inverse);
  EXPECT_EQ(parameter_count(*model), encoder + decoder + inverse);
  EXPECT_EQ(parameter_count(*model), 293450);
  EXPECT_FALSE(model->state_prior);

  // Kitchen preset: E = 128 and 5 decoder blocks.
  SkillModel kitchen(SkillModelConfig::kitchen(60, 9));
  EXPECT_EQ(parameter_count(*kitchen->encoder), (69 * 128 + 128) + lstm + (128 * 128 + 128) + (128 * 20 + 20));
  EXPECT_EQ(parameter_count(*kitchen->decoder), (70 * 128 + 128) + 5 * block + (128 * 9 + 9));
  EXPECT_DOUBLE_EQ(kitchen->config().beta, 5e-4);
}

TEST(SkillModel, InitialisationIsXavierWithZeroBiasesAndForgetGateOne) {
  seed_torch(1);
  SkillModel model(SkillModelConfig::maze(4, 2));
  for (const auto& named : model->named_parameters()) {
    const auto& name = named.key();
    const auto& p = named.value();
    if (name.find("bias_ih") != std::string::npos) {
      EXPECT_TRUE(torch::equal(p.narrow(0, 128, 128), torch::ones({128}))) << name;
      EXPECT_EQ(p.abs().sum().item<double>(), 128.0) << name;  // every other gate zero
    } else if (name.find("bias_hh") != std::string::npos || (name.find(".bias") != std::string::npos && name.find("norm") == std::string::npos)) {
      EXPECT_EQ(p.abs().sum().item<double>(), 0.0) << name;
    } else if (name.find("norm.weight") != std::string::npos) {
      EXPECT_TRUE(torch::equal(p, torch::ones_like(p))) << name;
    }
  }
  // Xavier normal: std = sqrt(2 / (fan_in + fan_out)); check the large matrices within 5%.
  const auto w_hh = model->encoder->lstm->all_weights()[1];  // [512, 128]
  EXPECT_NEAR(w_hh.std().item<double>(), std::sqrt(2.0 / (128 + 512)), 0.05 * std::sqrt(2.0 / 640));
  EXPECT_NEAR(w_hh.mean().item<double>(), 0.0, 0.003);
  const auto& block = model->decoder->mlp->named_parameters()["block0_linear.weight"];
  EXPECT_NEAR(block.std().item<double>(), std::sqrt(2.0 / 256), 0.05 * std::sqrt(2.0 / 256));
}

// The encoder composes step_embed into the LSTM's input weights; it must equal running the
// modules one after another, in value and in every parameter's gradient.
TEST(SkillModel, EncoderEqualsExplicitEmbedThenLstm) {
  seed_torch(2);
  SkillModelConfig c = SkillModelConfig::maze(4, 2);
  SkillEncoder encoder(c);
  const auto batch = random_batch(5, 10, 4, 2);
  const auto fused = encoder->forward(batch.states, batch.actions);

  const auto inputs = torch::cat({batch.actions, batch.states.narrow(1, 0, 10)}, 2);
  const auto lstm_out = std::get<0>(encoder->lstm->forward(encoder->step_embed->forward(inputs)));
  const auto params = encoder->head->forward(encoder->output->forward(lstm_out.select(1, 9)));
  const auto explicit_ = DiagonalGaussian::from_params(params);
  EXPECT_TRUE(torch::allclose(fused.mu, explicit_.mu, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(fused.log_sigma, explicit_.log_sigma, 1e-5, 1e-6));

  auto gradients = [&](const DiagonalGaussian& g) {
    encoder->zero_grad();
    (g.mu.square().sum() + g.log_sigma.sum()).backward({}, /*retain_graph=*/true);
    std::vector<torch::Tensor> grads;
    for (const auto& p : encoder->parameters()) grads.push_back(p.grad().clone());
    return grads;
  };
  const auto fused_grads = gradients(fused), explicit_grads = gradients(explicit_);
  ASSERT_EQ(fused_grads.size(), explicit_grads.size());
  for (size_t i = 0; i < fused_grads.size(); ++i) {
    EXPECT_GT(explicit_grads[i].abs().sum().item<double>(), 0.0) << i;
    EXPECT_TRUE(torch::allclose(fused_grads[i], explicit_grads[i], 1e-4, 1e-6)) << "parameter " << i;
  }
}

TEST(SkillModel, LossTermsFollowTheirDefinitions) {
  seed_torch(3);
  for (auto kind : {PriorLoss::DetachedNll, PriorLoss::AnalyticKl}) {
    SkillModelConfig c = SkillModelConfig::maze(4, 2);
    c.prior_loss = kind;
    c.with_state_prior = true;
    c.latent_reduction = LatentReduction::Sum;  // the sums written out below (the mean: the next test)
    SkillModel model(c);
    const auto batch = random_batch(8, 10, 4, 2);
    const auto out = model->forward(batch);
    const auto l = model->loss(batch, out);
    const double rec = 0.5 * (out.reconstruction - batch.actions).square().mean().item<double>();
    EXPECT_NEAR(l.rec.item<double>(), rec, 1e-6);
    // KL(q || N(0, I)) per row, summed over the 10 latent dims, averaged over the 8 rows.
    const auto mu = out.posterior.mu, ls = out.posterior.log_sigma;
    const double kl = (0.5 * ((2 * ls).exp() + mu.square() - 1) - ls).sum(1).mean().item<double>();
    EXPECT_NEAR(l.kl.item<double>(), kl, 1e-5);
    double inverse_term, prior_term;
    if (kind == PriorLoss::DetachedNll) {
      inverse_term = -out.inverse.log_prob(out.z).mean().item<double>();
      prior_term = -out.state_prior.log_prob(out.z).mean().item<double>();
    } else {
      inverse_term = out.posterior.kl_to(out.inverse).mean().item<double>();
      prior_term = out.posterior.kl_to(out.state_prior).mean().item<double>();
    }
    EXPECT_NEAR(l.inverse_prior.item<double>(), inverse_term, 1e-4);
    EXPECT_NEAR(l.state_prior.item<double>(), prior_term, 1e-4);
    EXPECT_NEAR(l.total.item<double>(), rec + c.beta * kl + inverse_term + prior_term, 1e-4);
  }
}

// For a known posterior N(0.5, e^-0.4) and inverse model N(0.3, e^0.2) in each of the 10 latent
// dimensions, the terms take their closed forms: per dimension (the authors' mean over dimensions)
// by default, 10x that with latent_reduction sum.
TEST(SkillModel, KlAndPriorTermsReduceOverLatentDimensionsAsSet) {
  const int64_t B = 4, Z = 10;
  SkillForward out;
  out.posterior = DiagonalGaussian(torch::full({B, Z}, 0.5), torch::full({B, Z}, -0.2));
  out.inverse = DiagonalGaussian(torch::full({B, Z}, 0.3), torch::full({B, Z}, 0.1));
  out.z = torch::full({B, Z}, 0.7);
  out.reconstruction = torch::zeros({B, 10, 2});
  const SkillBatch batch{torch::zeros({B, 11, 4}), torch::zeros({B, 10, 2})};
  const double kl_per_dim = 0.5 * (std::exp(-0.4) + 0.25 - 1.0) + 0.2;  // 0.5 (sigma^2 + mu^2 - 1) - log sigma
  const double nll_per_dim = 0.5 * std::log(2 * M_PI) + 0.1 + 0.5 * std::pow((0.7 - 0.3) / std::exp(0.1), 2);
  EXPECT_EQ(SkillModelConfig::maze(4, 2).latent_reduction, LatentReduction::Mean);
  EXPECT_EQ(SkillModelConfig::kitchen(60, 9).latent_reduction, LatentReduction::Mean);
  for (const auto reduction : {LatentReduction::Mean, LatentReduction::Sum}) {
    SkillModelConfig c = SkillModelConfig::maze(4, 2);
    if (reduction == LatentReduction::Sum) c.latent_reduction = reduction;
    SkillModel model(c);
    const auto l = model->loss(batch, out);
    const double dims = reduction == LatentReduction::Mean ? 1.0 : static_cast<double>(Z);
    EXPECT_NEAR(l.kl.item<double>(), dims * kl_per_dim, 1e-6) << latent_reduction_name(reduction);
    EXPECT_NEAR(l.inverse_prior.item<double>(), dims * nll_per_dim, 1e-5) << latent_reduction_name(reduction);
  }
  EXPECT_EQ(latent_reduction_from_string("mean"), LatentReduction::Mean);
  EXPECT_EQ(std::string(latent_reduction_name(LatentReduction::Sum)), "sum");
  expect_error([] { latent_reduction_from_string("max"); }, {"'max'", "sum, mean"});
}

// The prior term trains q_psi only: its gradient never reaches the encoder or decoder.
TEST(SkillModel, PriorTermTrainsOnlyTheInverseModel) {
  for (auto kind : {PriorLoss::DetachedNll, PriorLoss::AnalyticKl}) {
    seed_torch(4);
    SkillModelConfig c = SkillModelConfig::maze(4, 2);
    c.prior_loss = kind;
    SkillModel model(c);
    const auto l = model->loss(random_batch(8, 10, 4, 2));
    model->zero_grad();
    l.inverse_prior.backward();
    for (const auto& p : model->encoder->parameters())
      EXPECT_TRUE(!p.grad().defined() || p.grad().abs().sum().item<double>() == 0.0) << prior_loss_name(kind);
    double inverse_grad = 0;
    for (const auto& p : model->inverse->parameters()) inverse_grad += p.grad().abs().sum().item<double>();
    EXPECT_GT(inverse_grad, 0.0);
  }
}

TEST(SkillModel, EvalModeInferenceWorksWithoutGradients) {
  seed_torch(5);
  SkillModel model(SkillModelConfig::maze(4, 2));
  model->train();
  for (int i = 0; i < 3; ++i) model->forward(random_batch(16, 10, 4, 2));  // move BatchNorm running stats
  model->eval();
  torch::NoGradGuard no_grad;
  const auto s = torch::randn({1, 4}), goal = torch::randn({1, 4});
  const auto q = model->inverse->forward(s, goal);  // a batch of one: only possible in eval mode
  const auto a1 = model->decoder->forward(s, q.mu);
  const auto a2 = model->decoder->forward(s, q.mu);
  EXPECT_EQ(a1.sizes(), torch::IntArrayRef({1, 2}));
  EXPECT_FALSE(a1.requires_grad());
  EXPECT_TRUE(torch::equal(a1, a2));
  // Eval-mode outputs do not depend on the rest of the batch.
  const auto many = model->decoder->forward(torch::cat({s, torch::randn({7, 4})}), torch::cat({q.mu, torch::randn({7, 10})}));
  EXPECT_TRUE(torch::allclose(many.narrow(0, 0, 1), a1, 1e-5, 1e-6));
}

// Episodes with one constant action each (a "skill"), states integrating it: the window's actions
// are explained by two numbers the encoder can read from the actions and the inverse model from
// the displacement s_t+H - s_t.
Dataset constant_skill_dataset(int episodes, int length, uint64_t seed) {
  Dataset data;
  const int64_t rows = int64_t{episodes} * length;
  data.observations = Array2D(rows, 2);
  data.actions = Array2D(rows, 2);
  data.rewards.assign(static_cast<size_t>(rows), 0.0);
  data.terminals.assign(static_cast<size_t>(rows), 0);
  data.timeouts.assign(static_cast<size_t>(rows), 0);
  Rng rng(seed);
  int64_t t = 0;
  for (int e = 0; e < episodes; ++e) {
    const double ax = rng.uniform(-1, 1), ay = rng.uniform(-1, 1);
    double x = rng.uniform(-1, 1), y = rng.uniform(-1, 1);
    for (int k = 0; k < length; ++k, ++t) {
      data.observations.at(t, 0) = x;
      data.observations.at(t, 1) = y;
      data.actions.at(t, 0) = ax;
      data.actions.at(t, 1) = ay;
      x += 0.1 * ax;
      y += 0.1 * ay;
    }
    data.timeouts[static_cast<size_t>(t - 1)] = 1;
  }
  return data;
}

// Mean squared gap between inverse and posterior means, relative to the spread of the posterior
// means (1 = the inverse model explains nothing of where the encoder puts a window).
double inverse_gap(SkillModel& model, const SkillBatch& batch) {
  torch::NoGradGuard no_grad;
  model->eval();
  const auto out = model->forward(batch);
  model->train();
  const auto spread = (out.posterior.mu - out.posterior.mu.mean(0, true)).square().sum(1).mean();
  const auto gap = (out.inverse.mu - out.posterior.mu).square().sum(1).mean();
  return (gap / spread).item<double>();
}

// 400 Adam steps of batch 64 on 6,000 rows (about a second). Predicting zero actions scores
// 0.5 E[a^2] = 1/6; with beta = 1e-2 the KL term keeps the fit from going much below ~0.013. Stated
// bounds: rec < 0.025, and the inverse model's gap below 0.6 and below 0.35 of its starting value.
// Over torch seeds 0-9 this setup reaches rec 0.013-0.019 and gap 0.07-0.53 (from 1.5-3.7), the
// worst gap ratio being 0.30.
void expect_training_fits(PriorLoss prior_loss) {
  set_torch_threads(1);
  seed_torch(6);
  const Dataset data = constant_skill_dataset(200, 30, 1);
  const WindowSampler sampler(data, split_episodes(data), {10, WindowSampling::UniformWindow});
  SkillModelConfig c = SkillModelConfig::maze(2, 2);  // smaller widths keep the test fast
  c.encoder_step_width = 32;
  c.encoder_hidden = 32;
  c.encoder_embed = 16;
  c.decoder_hidden = 32;
  c.decoder_blocks = 2;
  c.inverse_hidden = 32;
  c.inverse_blocks = 2;
  c.prior_loss = prior_loss;
  SkillModel model(c);
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(3e-3));
  Rng rng(7);
  const auto probe = sample_skill_batch(sampler, rng, 256);
  const double rec_before = model->loss(probe).rec.item<double>();
  const double gap_before = inverse_gap(model, probe);
  for (int step = 0; step < 400; ++step) {
    const auto l = model->loss(sample_skill_batch(sampler, rng, 64));
    optimizer.zero_grad();
    l.total.backward();
    optimizer.step();
  }
  model->eval();
  const double rec_after = model->loss(probe).rec.item<double>();
  const double gap_after = inverse_gap(model, probe);
  std::printf("%s: rec %.4f -> %.4f, inverse gap %.3f -> %.3f\n", prior_loss_name(prior_loss), rec_before, rec_after,
              gap_before, gap_after);
  EXPECT_LT(rec_after, 0.025);
  EXPECT_LT(rec_after, 0.1 * rec_before);
  EXPECT_LT(gap_after, 0.6);
  EXPECT_LT(gap_after, 0.35 * gap_before);
}

TEST(SkillModel, TrainingReconstructsAndAlignsTheInverseModel) { expect_training_fits(PriorLoss::DetachedNll); }

TEST(SkillModel, TrainingWithAnalyticKlPriorAlsoAligns) { expect_training_fits(PriorLoss::AnalyticKl); }

TEST(SkillModel, SpirlVariantHasStatePriorInsteadOfInverse) {
  SkillModelConfig c = SkillModelConfig::maze(4, 2);
  c.with_inverse = false;
  c.with_state_prior = true;
  SkillModel model(c);
  EXPECT_FALSE(model->inverse);
  ASSERT_TRUE(model->state_prior);
  const int64_t block = 128 * 128 + 2 * 128;
  EXPECT_EQ(parameter_count(*model->state_prior), (4 * 128 + 128) + 6 * block + (128 * 20 + 20));
  const auto l = model->loss(random_batch(4, 10, 4, 2));
  EXPECT_FALSE(l.inverse_prior.defined());
  ASSERT_TRUE(l.state_prior.defined());
  EXPECT_NEAR(l.total.item<double>(), (l.rec + c.beta * l.kl + l.state_prior).item<double>(), 1e-5);
}

TEST(SkillModel, PriorLossNamesRoundTrip) {
  for (auto k : {PriorLoss::DetachedNll, PriorLoss::AnalyticKl}) EXPECT_EQ(prior_loss_from_string(prior_loss_name(k)), k);
  expect_error([] { prior_loss_from_string("kl"); },
               {"prior loss 'kl'", "detached_nll, analytic_kl"});
}

}  // namespace
}  // namespace fist
