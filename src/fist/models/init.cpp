#include "fist/models/init.h"

namespace fist {

void init_linear(const torch::nn::Linear& layer) {
  torch::NoGradGuard no_grad;
  torch::nn::init::xavier_normal_(layer->weight);
  if (layer->bias.defined()) layer->bias.zero_();
}

void init_lstm(const torch::nn::LSTM& lstm, double forget_bias) {
  torch::NoGradGuard no_grad;
  const int64_t hidden = lstm->options.hidden_size();
  for (auto& named : lstm->named_parameters()) {
    auto& p = named.value();
    if (named.key().rfind("weight", 0) == 0) {
      torch::nn::init::xavier_normal_(p);
    } else {
      p.zero_();
      if (named.key().rfind("bias_ih", 0) == 0) p.narrow(0, hidden, hidden).fill_(forget_bias);
    }
  }
}

}  // namespace fist
