#include "fist/models/radam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "fist/models/torch_setup.h"

namespace fist {
namespace {

// With a constant gradient g the moments are known in closed form: m_hat = g and
// sqrt(v_t) = |g| sqrt(1 - b2^t), so step t moves the parameter by lr * g while rho_t <= 5 and by
// lr * r_t * g sqrt(1 - b2^t) / (|g| sqrt(1 - b2^t) + eps) after.
TEST(RAdam, ConstantGradientStepsMatchClosedForm) {
  set_torch_threads(1);
  const double lr = 0.01, b1 = 0.9, b2 = 0.999, eps = 1e-8;
  const std::vector<double> g = {0.5, -2.0, 3e-3};
  auto p = torch::tensor({1.0, 1.0, 1.0}, torch::dtype(torch::kFloat64).requires_grad(true));
  RAdam optimizer({p}, RAdamOptions(lr));
  std::vector<double> expected = {1.0, 1.0, 1.0};
  const double rho_inf = 2 / (1 - b2) - 1;
  int rectified_steps = 0;
  for (int t = 1; t <= 10; ++t) {
    optimizer.zero_grad();
    (p * torch::tensor(g, torch::kFloat64)).sum().backward();
    optimizer.step();
    const double bc2 = 1 - std::pow(b2, t);
    const double rho_t = rho_inf - 2 * t * std::pow(b2, t) / bc2;
    for (size_t i = 0; i < g.size(); ++i) {
      if (rho_t > 5) {
        const double r = std::sqrt((rho_t - 4) * (rho_t - 2) * rho_inf / ((rho_inf - 4) * (rho_inf - 2) * rho_t));
        expected[i] -= lr * r * g[i] * std::sqrt(bc2) / (std::abs(g[i]) * std::sqrt(bc2) + eps);
      } else {
        expected[i] -= lr * g[i];
      }
    }
    rectified_steps += rho_t > 5;
    for (size_t i = 0; i < g.size(); ++i) EXPECT_NEAR(p[i].item<double>(), expected[i], 1e-12) << "step " << t;
  }
  // rho_t first exceeds 5 at step 6 for b2 = 0.999: both branches ran.
  EXPECT_EQ(rectified_steps, 5);
}

TEST(RAdam, HandComputedFirstRectifiedStep) {
  // Step 6, b2 = 0.999: rho_inf = 1999, rho_6 = 1999 - 12 * 0.999^6 / (1 - 0.999^6) = 5.9941638
  // (rho_5 = 4.99600 is still below 5), r_6 = sqrt(1.9941638 * 3.9941638 * 1999 / (1995 * 1997 *
  // 5.9941638)) = 0.02582111: the first rectified step is small. Worked out by hand, not here.
  const double r6 = 0.02582111;
  auto p = torch::zeros({1}, torch::dtype(torch::kFloat64).requires_grad(true));
  RAdam optimizer({p}, RAdamOptions(0.1));
  for (int t = 1; t <= 6; ++t) {
    optimizer.zero_grad();
    p.sum().backward();  // gradient 1
    optimizer.step();
  }
  // Five plain steps of lr * m_hat = 0.1, then 0.1 * r_6 * 1 (eps negligible).
  EXPECT_NEAR(p.item<double>(), -0.5 - 0.1 * r6, 1e-9);  // -0.502582111
}

TEST(RAdam, VaryingGradientMatchesScalarReference) {
  // f(p) = 0.5 * c * p^2 per element, gradient c * p; a scalar re-derivation of PyTorch's RAdam.
  const double lr = 0.05, b1 = 0.9, b2 = 0.999, eps = 1e-8, wd = 0.01;
  auto p = torch::tensor({0.7, -1.3}, torch::dtype(torch::kFloat64).requires_grad(true));
  const std::vector<double> c = {2.0, 0.5};
  RAdam optimizer({p}, RAdamOptions(lr).weight_decay(wd));
  std::vector<double> q = {0.7, -1.3}, m(2, 0.0), v(2, 0.0);
  const double rho_inf = 2 / (1 - b2) - 1;
  for (int t = 1; t <= 12; ++t) {
    optimizer.zero_grad();
    (0.5 * torch::tensor(c, torch::kFloat64) * p * p).sum().backward();
    optimizer.step();
    for (int i = 0; i < 2; ++i) {
      const double grad = c[i] * q[i] + wd * q[i];
      m[i] = b1 * m[i] + (1 - b1) * grad;
      v[i] = b2 * v[i] + (1 - b2) * grad * grad;
      const double bc1 = 1 - std::pow(b1, t), bc2 = 1 - std::pow(b2, t);
      const double rho_t = rho_inf - 2 * t * std::pow(b2, t) / bc2;
      if (rho_t > 5) {
        const double r = std::sqrt((rho_t - 4) * (rho_t - 2) * rho_inf / ((rho_inf - 4) * (rho_inf - 2) * rho_t));
        q[i] -= lr * (m[i] / bc1) * r * std::sqrt(bc2) / (std::sqrt(v[i]) + eps);
      } else {
        q[i] -= lr * m[i] / bc1;
      }
    }
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(p[i].item<double>(), q[i], 1e-12) << "step " << t;
  }
}

TEST(RAdam, StateRoundTripsThroughSerialization) {
  auto make = [] { return torch::tensor({0.3f, -0.2f, 0.9f}, torch::requires_grad()); };
  auto run = [](torch::Tensor& p, RAdam& opt, int steps) {
    for (int t = 0; t < steps; ++t) {
      opt.zero_grad();
      (p * p * p).sum().backward();
      opt.step();
    }
  };
  auto p1 = make();
  RAdam o1({p1}, RAdamOptions(0.01));
  run(p1, o1, 7);
  std::stringstream buffer;
  {
    torch::serialize::OutputArchive archive;
    o1.save(archive);
    archive.save_to(buffer);
  }
  auto p2 = make();
  {
    torch::NoGradGuard no_grad;
    p2.copy_(p1);
  }
  RAdam o2({p2}, RAdamOptions(0.5));  // options and state come from the archive
  {
    torch::serialize::InputArchive archive;
    archive.load_from(buffer);
    o2.load(archive);
  }
  EXPECT_DOUBLE_EQ(static_cast<const RAdamOptions&>(o2.param_groups()[0].options()).lr(), 0.01);
  run(p1, o1, 5);
  run(p2, o2, 5);
  EXPECT_TRUE(torch::equal(p1, p2));
}

}  // namespace
}  // namespace fist
