#include "fist/agents/action_agent.h"

#include <gtest/gtest.h>

#include <cmath>

namespace fist {
namespace {

// s (2 values) -> (mu, log sigma) of a 2-d action: mu = (s0, -s1), log sigma = (log 0.5, log 2) via the bias.
DenseNetwork linear_gaussian() {
  const float weight[8] = {1, 0, 0, -1, 0, 0, 0, 0};  // [out 4, in 2], row-major
  const float bias[4] = {0, 0, std::log(0.5f), std::log(2.0f)};
  DenseNetwork net;
  net.add_layer(2, 4, weight, bias, Activation::None);
  return net;
}

}  // namespace

TEST(ActionAgent, ActsWithTheMeanUnlessSampling) {
  EXPECT_TRUE(ActionAgentOptions{}.sample);  // the authors' baselines sample by default
  ActionAgentOptions mean;
  mean.sample = false;
  ActionAgent agent(linear_gaussian(), 2, 2, nullptr, 1, mean);
  agent.reset(0, 3);
  const double obs[2] = {0.25, 0.75};
  double a[2];
  agent.act_batch(1, obs, a);
  EXPECT_FLOAT_EQ(a[0], 0.25f);
  EXPECT_FLOAT_EQ(a[1], -0.75f);
}

// Sampled actions follow N(mu, sigma^2) with the network's sigma, and repeat for a seed.
TEST(ActionAgent, SampledActionsFollowTheGaussianAndRepeatForASeed) {
  ActionAgentOptions o;
  o.sample = true;
  ActionAgent agent(linear_gaussian(), 2, 2, nullptr, 2, o);
  const double obs[4] = {0.25, 0.75, 0.25, 0.75};
  double a[4];
  agent.reset(0, 9);
  agent.reset(1, 9);
  agent.act_batch(2, obs, a);
  EXPECT_EQ(a[0], a[2]);  // same seed, same draw
  EXPECT_EQ(a[1], a[3]);
  agent.reset(1, 10);
  agent.act_batch(2, obs, a);
  EXPECT_NE(a[0], a[2]);
  const int n = 20000;
  double sum[2] = {0, 0}, sum_sq[2] = {0, 0};
  for (int k = 0; k < n; ++k) {
    agent.act_batch(1, obs, a);
    for (int d = 0; d < 2; ++d) sum[d] += a[d], sum_sq[d] += a[d] * a[d];
  }
  const double mu[2] = {0.25, -0.75}, sigma[2] = {0.5, 2.0};
  for (int d = 0; d < 2; ++d) {
    const double mean = sum[d] / n, sd = std::sqrt(sum_sq[d] / n - mean * mean);
    EXPECT_NEAR(mean, mu[d], 4 * sigma[d] / std::sqrt(n)) << d;
    EXPECT_NEAR(sd, sigma[d], 0.03 * sigma[d]) << d;
  }
}

}  // namespace fist
