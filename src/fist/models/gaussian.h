#pragma once
// Diagonal Gaussian over the last tensor dimension, parameterised by mean and log standard
// deviation (the form every FIST network outputs). Densities and divergences sum over the last
// dimension and keep the leading (batch) dimensions, so callers choose how to reduce over a batch.
#include <torch/torch.h>

namespace fist {

struct DiagonalGaussian {
  torch::Tensor mu;         // [..., D]
  torch::Tensor log_sigma;  // [..., D], same shape as mu

  DiagonalGaussian() = default;
  DiagonalGaussian(torch::Tensor mean, torch::Tensor log_std);

  // Splits the last dimension of `params` ([..., 2D]) into (mu, log sigma) and clamps log sigma to
  // [log_sigma_min, log_sigma_max], as the authors' networks do to keep sigma finite.
  static DiagonalGaussian from_params(const torch::Tensor& params, double log_sigma_min = -10.0,
                                      double log_sigma_max = 2.0);

  torch::Tensor sigma() const { return log_sigma.exp(); }
  int64_t dim() const { return mu.size(-1); }

  // Reparameterised sample mu + sigma * eps, eps ~ N(0, I) from torch's global generator:
  // gradients flow into mu and log sigma.
  torch::Tensor rsample() const;
  // The same with caller-supplied noise (tests, deterministic replays).
  torch::Tensor rsample(const torch::Tensor& standard_normal_noise) const;

  // log N(x; mu, sigma^2) summed over the last dimension: shape [...].
  torch::Tensor log_prob(const torch::Tensor& x) const;
  // KL(this || other), closed form, summed over the last dimension: shape [...].
  torch::Tensor kl_to(const DiagonalGaussian& other) const;
  // KL(this || N(0, I)), closed form, summed over the last dimension: shape [...].
  torch::Tensor kl_to_standard_normal() const;

  // A copy cut from the autograd graph (the "detached posterior" of the prior term).
  DiagonalGaussian detach() const { return {mu.detach(), log_sigma.detach()}; }
};

}  // namespace fist
