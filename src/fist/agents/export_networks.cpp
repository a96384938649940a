#include "fist/agents/export_networks.h"

#include "fist/common/error.h"

namespace fist {
namespace {

std::vector<float> to_floats(const torch::Tensor& t) {
  const auto c = t.detach().to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

void add_linear(DenseNetwork& net, torch::nn::LinearImpl& linear, Activation act, float slope) {
  const auto w = to_floats(linear.weight);
  const auto b = linear.bias.defined() ? to_floats(linear.bias) : std::vector<float>();
  net.add_layer(linear.weight.size(1), linear.weight.size(0), w.data(), b.empty() ? nullptr : b.data(), act, slope);
}

}  // namespace

DenseNetwork export_block_mlp(BlockMlpImpl& mlp) {
  torch::NoGradGuard no_grad;
  const auto& c = mlp.config();
  const float slope = static_cast<float>(c.leaky_slope);
  std::map<std::string, std::shared_ptr<torch::nn::Module>> children;
  for (const auto& item : mlp.named_children()) children[item.key()] = item.value();
  auto linear = [&](const std::string& name) -> torch::nn::LinearImpl& {
    const auto it = children.find(name);
    auto* l = it == children.end() ? nullptr : it->second->as<torch::nn::LinearImpl>();
    if (!l) throw Error("export: block MLP has no linear layer '" + name + "'");
    return *l;
  };
  DenseNetwork net;
  add_linear(net, linear("input"), Activation::LeakyRelu, slope);
  for (int64_t b = 0; b < c.blocks; ++b) {
    // BatchNorm (running statistics) after a bias-free linear: y = s * (W h - mean) + beta with
    // s = gamma / sqrt(var + eps), i.e. the linear layer (s * W, beta - s * mean).
    auto& lin = linear("block" + std::to_string(b) + "_linear");
    const auto it = children.find("block" + std::to_string(b) + "_norm");
    auto* bn = it == children.end() ? nullptr : it->second->as<torch::nn::BatchNorm1dImpl>();
    if (!bn) throw Error("export: block MLP has no batch norm for block " + std::to_string(b));
    const auto scale = bn->weight / torch::sqrt(bn->running_var + bn->options.eps());
    auto w = lin.weight * scale.unsqueeze(1);
    auto bias = bn->bias - scale * bn->running_mean;
    if (lin.bias.defined()) bias = bias + scale * lin.bias;
    const auto wf = to_floats(w), bf = to_floats(bias);
    net.add_layer(w.size(1), w.size(0), wf.data(), bf.data(), Activation::LeakyRelu, slope);
  }
  add_linear(net, linear("output"), Activation::None, slope);
  return net;
}

DenseNetwork export_distance_encoder(DistanceModelImpl& distance) {
  torch::NoGradGuard no_grad;
  DenseNetwork net;
  for (size_t k = 0; k < distance.layers.size(); ++k)
    add_linear(net, *distance.layers[k], k + 1 < distance.layers.size() ? Activation::Relu : Activation::None, 0.f);
  return net;
}

FistNetworks export_fist_networks(SkillModelImpl& model, DistanceModelImpl* distance) {
  const auto& c = model.config();
  if (!model.inverse && !model.state_prior)
    throw Error("export: the skill model has neither an inverse skill model nor a state prior to select skills");
  FistNetworks n;
  n.decoder = export_block_mlp(*model.decoder->mlp);
  if (model.inverse) n.inverse = export_block_mlp(*model.inverse->mlp);
  if (model.state_prior) n.state_prior = export_block_mlp(*model.state_prior->mlp);
  if (distance) n.distance_encoder = export_distance_encoder(*distance);
  n.state_dim = c.state_dim;
  n.action_dim = c.action_dim;
  n.latent_dim = c.latent_dim;
  n.goal_dim = model.inverse ? c.inverse_goal_size() : c.state_dim;
  n.goal_relative = model.inverse && c.inverse_goal_relative;
  n.hidden_state_dims = c.hidden_state_dims;
  n.log_sigma_min = static_cast<float>(c.log_sigma_min);
  n.log_sigma_max = static_cast<float>(c.log_sigma_max);
  return n;
}

DenseNetwork export_action_policy(ActionPolicyImpl& policy) { return export_block_mlp(*policy.mlp); }

}  // namespace fist
