#include "fist/models/radam.h"

#include <cmath>

#include "fist/common/error.h"

namespace fist {

void RAdamOptions::serialize(torch::serialize::OutputArchive& archive) const {
  _TORCH_OPTIM_SERIALIZE_TORCH_ARG(lr);
  _TORCH_OPTIM_SERIALIZE_TORCH_ARG(beta1);
  _TORCH_OPTIM_SERIALIZE_TORCH_ARG(beta2);
  _TORCH_OPTIM_SERIALIZE_TORCH_ARG(eps);
  _TORCH_OPTIM_SERIALIZE_TORCH_ARG(weight_decay);
}

void RAdamOptions::serialize(torch::serialize::InputArchive& archive) {
  _TORCH_OPTIM_DESERIALIZE_TORCH_ARG(double, lr);
  _TORCH_OPTIM_DESERIALIZE_TORCH_ARG(double, beta1);
  _TORCH_OPTIM_DESERIALIZE_TORCH_ARG(double, beta2);
  _TORCH_OPTIM_DESERIALIZE_TORCH_ARG(double, eps);
  _TORCH_OPTIM_DESERIALIZE_TORCH_ARG(double, weight_decay);
}

void RAdamParamState::serialize(torch::serialize::OutputArchive& archive) const {
  _TORCH_OPTIM_SERIALIZE_TORCH_ARG(step);
  _TORCH_OPTIM_SERIALIZE_TORCH_ARG(exp_avg);
  _TORCH_OPTIM_SERIALIZE_TORCH_ARG(exp_avg_sq);
}

void RAdamParamState::serialize(torch::serialize::InputArchive& archive) {
  _TORCH_OPTIM_DESERIALIZE_TORCH_ARG(int64_t, step);
  _TORCH_OPTIM_DESERIALIZE_TORCH_ARG(torch::Tensor, exp_avg);
  _TORCH_OPTIM_DESERIALIZE_TORCH_ARG(torch::Tensor, exp_avg_sq);
}

RAdam::RAdam(std::vector<torch::optim::OptimizerParamGroup> param_groups, RAdamOptions defaults)
    : Optimizer(std::move(param_groups), std::make_unique<RAdamOptions>(defaults)) {
  if (!(defaults.lr() >= 0)) throw Error("RAdam: invalid learning rate " + std::to_string(defaults.lr()));
  if (!(defaults.eps() >= 0)) throw Error("RAdam: invalid eps " + std::to_string(defaults.eps()));
  if (!(defaults.beta1() >= 0 && defaults.beta1() < 1) || !(defaults.beta2() >= 0 && defaults.beta2() < 1))
    throw Error("RAdam: betas must lie in [0, 1)");
  if (!(defaults.weight_decay() >= 0)) throw Error("RAdam: invalid weight_decay");
}

torch::Tensor RAdam::step(LossClosure closure) {
  torch::NoGradGuard no_grad;
  torch::Tensor loss;
  if (closure != nullptr) {
    at::AutoGradMode enable_grad(true);
    loss = closure();
  }
  for (auto& group : param_groups_) {
    const auto& options = static_cast<const RAdamOptions&>(group.options());
    const double beta1 = options.beta1(), beta2 = options.beta2();
    const double rho_inf = 2.0 / (1.0 - beta2) - 1.0;
    for (auto& p : group.params()) {
      if (!p.grad().defined()) continue;
      auto grad = p.grad();
      if (grad.is_sparse()) throw Error("RAdam does not support sparse gradients");
      const auto key = c10::guts::to_string(p.unsafeGetTensorImpl());
      auto found = state_.find(key);
      if (found == state_.end()) {
        auto fresh = std::make_unique<RAdamParamState>();
        fresh->step(0);
        fresh->exp_avg(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        fresh->exp_avg_sq(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        found = state_.emplace(key, std::move(fresh)).first;
      }
      auto& state = static_cast<RAdamParamState&>(*found->second);
      state.step(state.step() + 1);
      const double t = static_cast<double>(state.step());
      if (options.weight_decay() != 0) grad = grad.add(p, options.weight_decay());

      auto& exp_avg = state.exp_avg();
      auto& exp_avg_sq = state.exp_avg_sq();
      exp_avg.mul_(beta1).add_(grad, 1.0 - beta1);
      exp_avg_sq.mul_(beta2).addcmul_(grad, grad, 1.0 - beta2);

      const double bias_correction1 = 1.0 - std::pow(beta1, t);
      const double bias_correction2 = 1.0 - std::pow(beta2, t);
      const double rho_t = rho_inf - 2.0 * t * std::pow(beta2, t) / bias_correction2;
      if (rho_t > 5.0) {
        const double rect =
            std::sqrt((rho_t - 4.0) * (rho_t - 2.0) * rho_inf / ((rho_inf - 4.0) * (rho_inf - 2.0) * rho_t));
        // p -= (lr * rect * sqrt(bc2) / bc1) * m / (sqrt(v) + eps): one fused addcdiv instead of
        // PyTorch's four temporaries; the same quantity.
        const auto denom = exp_avg_sq.sqrt().add_(options.eps());
        p.addcdiv_(exp_avg, denom, -options.lr() * rect * std::sqrt(bias_correction2) / bias_correction1);
      } else {
        p.add_(exp_avg, -options.lr() / bias_correction1);
      }
    }
  }
  return loss;
}

void RAdam::save(torch::serialize::OutputArchive& archive) const { serialize(*this, archive); }

void RAdam::load(torch::serialize::InputArchive& archive) {
  serialize(*this, archive);  // per-parameter state, remapped onto this optimizer's parameters
  // torch's helper restores only that state; also restore each group's hyper-parameters (as
  // PyTorch's load_state_dict does) so a resumed run continues with the settings it was saved with.
  torch::serialize::InputArchive groups_archive;
  archive.read("param_groups", groups_archive);
  std::vector<std::pair<std::vector<std::string>, std::unique_ptr<torch::optim::OptimizerOptions>>> saved;
  torch::optim::detail::serialize<RAdamOptions>(groups_archive, saved);
  if (saved.size() != param_groups_.size())
    throw Error("RAdam: checkpoint has " + std::to_string(saved.size()) + " parameter groups, optimiser has " +
                std::to_string(param_groups_.size()));
  for (size_t i = 0; i < saved.size(); ++i) param_groups_[i].set_options(std::move(saved[i].second));
}

}  // namespace fist
