#include "fist/models/cross_process.h"

namespace fist {

torch::Tensor global_batch_norm(const torch::Tensor& x, torch::nn::BatchNorm1dImpl& norm, CrossProcess& group) {
  const int64_t channels = x.size(1);
  // One all-reduce of [sum x, sum x^2] (each costs a round trip between the processes), in float64
  // so that E[x^2] - E[x]^2 keeps a single process's BatchNorm's precision. Every process holds
  // the same number of rows (its shard of the global batch).
  const auto xd = x.to(torch::kFloat64);
  const auto totals = group.sum(torch::cat({xd.sum(0), xd.square().sum(0)}));
  const double count = static_cast<double>(x.size(0)) * group.world_size();
  const auto mean = totals.slice(0, 0, channels) / count;
  const auto variance = (totals.slice(0, channels, 2 * channels) / count - mean.square()).clamp_min(0.0);
  const double eps = norm.options.eps();
  const auto scale = torch::rsqrt(variance + eps).to(x.scalar_type());
  auto y = (x - mean.to(x.scalar_type())) * scale;
  if (norm.options.affine()) y = y * norm.weight + norm.bias;
  if (norm.options.track_running_stats()) {
    torch::NoGradGuard no_grad;
    const double momentum = norm.options.momentum().value_or(0.1);
    norm.running_mean.mul_(1 - momentum).add_(mean.detach().to(x.scalar_type()), momentum);
    norm.running_var.mul_(1 - momentum)
        .add_((variance.detach() * (count / std::max(1.0, count - 1))).to(x.scalar_type()), momentum);
    norm.num_batches_tracked.add_(1);
  }
  return y;
}

}  // namespace fist
