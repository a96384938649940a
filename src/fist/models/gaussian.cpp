#include "fist/models/gaussian.h"

#include <cmath>

#include "fist/common/error.h"

namespace fist {

DiagonalGaussian::DiagonalGaussian(torch::Tensor mean, torch::Tensor log_std)
    : mu(std::move(mean)), log_sigma(std::move(log_std)) {
  if (mu.sizes() != log_sigma.sizes()) throw Error("DiagonalGaussian: mu and log_sigma shapes differ");
}

DiagonalGaussian DiagonalGaussian::from_params(const torch::Tensor& params, double log_sigma_min,
                                               double log_sigma_max) {
  const int64_t two_d = params.size(-1);
  if (two_d % 2 != 0) throw Error("DiagonalGaussian: parameter width " + std::to_string(two_d) + " is odd");
  auto halves = params.chunk(2, -1);
  return {halves[0], halves[1].clamp(log_sigma_min, log_sigma_max)};
}

torch::Tensor DiagonalGaussian::rsample() const { return rsample(torch::randn_like(mu)); }

torch::Tensor DiagonalGaussian::rsample(const torch::Tensor& noise) const {
  return mu + log_sigma.exp() * noise;
}

torch::Tensor DiagonalGaussian::log_prob(const torch::Tensor& x) const {
  static const double half_log_two_pi = 0.5 * std::log(2.0 * M_PI);
  const auto standardised = (x - mu) * (-log_sigma).exp();
  return (-0.5 * standardised.square() - log_sigma - half_log_two_pi).sum(-1);
}

torch::Tensor DiagonalGaussian::kl_to(const DiagonalGaussian& other) const {
  // KL(p||q) = log(sq/sp) + (sp^2 + (mp-mq)^2) / (2 sq^2) - 1/2, per dimension.
  const auto inv_var_q = (-2.0 * other.log_sigma).exp();
  const auto var_p = (2.0 * log_sigma).exp();
  return (other.log_sigma - log_sigma + 0.5 * (var_p + (mu - other.mu).square()) * inv_var_q - 0.5).sum(-1);
}

torch::Tensor DiagonalGaussian::kl_to_standard_normal() const {
  // KL(p||N(0,1)) = (sp^2 + mp^2 - 1) / 2 - log sp, per dimension.
  return (0.5 * ((2.0 * log_sigma).exp() + mu.square() - 1.0) - log_sigma).sum(-1);
}

}  // namespace fist
