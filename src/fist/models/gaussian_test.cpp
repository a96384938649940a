#include "fist/models/gaussian.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fist/models/torch_setup.h"

namespace fist {
namespace {

torch::Tensor row(std::vector<float> values) { return torch::tensor(values).unsqueeze(0); }

TEST(DiagonalGaussian, KlToStandardNormalMatchesHandValues) {
  set_torch_threads(1);
  // mu (0.5, -1), sigma (1, 2): 0.5 (1 + 0.25 - 1) - 0 = 0.125 and 0.5 (4 + 1 - 1) - ln 2 = 1.3068528.
  const DiagonalGaussian p(row({0.5f, -1.0f}), row({0.0f, static_cast<float>(std::log(2.0))}));
  const auto kl = p.kl_to_standard_normal();
  ASSERT_EQ(kl.sizes(), torch::IntArrayRef({1}));
  EXPECT_NEAR(kl.item<double>(), 0.125 + 2.0 - std::log(2.0), 1e-6);
  // The standard normal itself: zero.
  const DiagonalGaussian unit(torch::zeros({3, 4}), torch::zeros({3, 4}));
  EXPECT_TRUE(torch::allclose(unit.kl_to_standard_normal(), torch::zeros({3})));
}

TEST(DiagonalGaussian, KlBetweenGaussiansMatchesHandValues) {
  // dim 1: p N(1, 1), q N(0, 2^2): ln 2 + (1 + 1) / 8 - 0.5 = 0.4431472.
  // dim 2: p N(0, 0.5^2), q N(0.5, 0.5^2): 0 + (0.25 + 0.25) / 0.5 - 0.5 = 0.5.
  const DiagonalGaussian p(row({1.0f, 0.0f}), row({0.0f, static_cast<float>(std::log(0.5))}));
  const DiagonalGaussian q(row({0.0f, 0.5f}), row({static_cast<float>(std::log(2.0)), static_cast<float>(std::log(0.5))}));
  EXPECT_NEAR(p.kl_to(q).item<double>(), std::log(2.0) + 0.25 - 0.5 + 0.5, 1e-6);
  EXPECT_NEAR(p.kl_to(p).item<double>(), 0.0, 1e-7);
  // Against N(0, I), kl_to and kl_to_standard_normal agree.
  const DiagonalGaussian unit(torch::zeros({1, 2}), torch::zeros({1, 2}));
  EXPECT_NEAR(p.kl_to(unit).item<double>(), p.kl_to_standard_normal().item<double>(), 1e-6);
}

TEST(DiagonalGaussian, LogProbMatchesHandValues) {
  // N(x=1; mu=0, sigma=2) = -0.5 (1/2)^2 - ln 2 - 0.5 ln 2 pi; N(x=0; 0, 1) = -0.5 ln 2 pi.
  const double c = 0.5 * std::log(2.0 * M_PI);
  const DiagonalGaussian p(row({0.0f, 0.0f}), row({static_cast<float>(std::log(2.0)), 0.0f}));
  EXPECT_NEAR(p.log_prob(row({1.0f, 0.0f})).item<double>(), -0.125 - std::log(2.0) - c - c, 1e-6);
}

TEST(DiagonalGaussian, KlAgreesWithMonteCarloOfLogProbs) {
  torch::manual_seed(0);
  const DiagonalGaussian p(torch::tensor({0.3f, -0.7f, 1.2f}), torch::tensor({-0.4f, 0.2f, 0.0f}));
  const DiagonalGaussian q(torch::tensor({-0.2f, 0.1f, 0.5f}), torch::tensor({0.1f, -0.3f, 0.4f}));
  const int64_t n = 200000;
  const DiagonalGaussian pn(p.mu.expand({n, 3}), p.log_sigma.expand({n, 3}));
  const DiagonalGaussian qn(q.mu.expand({n, 3}), q.log_sigma.expand({n, 3}));
  const auto x = pn.rsample();
  const double estimate = (pn.log_prob(x) - qn.log_prob(x)).mean().item<double>();
  EXPECT_NEAR(estimate, p.kl_to(q).item<double>(), 0.02);  // ~6 standard errors
}

TEST(DiagonalGaussian, FromParamsSplitsAndClamps) {
  const auto params = torch::tensor({{1.0f, 2.0f, -20.0f, 5.0f}});
  const auto g = DiagonalGaussian::from_params(params, -10.0, 2.0);
  EXPECT_TRUE(torch::equal(g.mu, torch::tensor({{1.0f, 2.0f}})));
  EXPECT_TRUE(torch::equal(g.log_sigma, torch::tensor({{-10.0f, 2.0f}})));
  EXPECT_EQ(g.dim(), 2);
}

TEST(DiagonalGaussian, RsampleIsReparameterised) {
  auto mu = torch::tensor({0.5f, -1.0f}, torch::requires_grad());
  auto log_sigma = torch::tensor({0.0f, std::log(3.0f)}, torch::requires_grad());
  const DiagonalGaussian p(mu, log_sigma);
  const auto noise = torch::tensor({2.0f, -1.0f});
  const auto z = p.rsample(noise);
  EXPECT_TRUE(torch::allclose(z, torch::tensor({2.5f, -4.0f})));
  z.sum().backward();
  EXPECT_TRUE(torch::allclose(mu.grad(), torch::ones({2})));
  // dz/dlog_sigma = sigma * eps = (2, -3).
  EXPECT_TRUE(torch::allclose(log_sigma.grad(), torch::tensor({2.0f, -3.0f})));
}

}  // namespace
}  // namespace fist
