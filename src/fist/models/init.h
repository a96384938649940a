#pragma once
// Weight initialisation as the authors do it: Xavier-normal weights and zero biases, with an LSTM's
// forget gate biased to 1 so that early training keeps the cell state (Jozefowicz et al. 2015).
#include <torch/torch.h>

namespace fist {

// Xavier-normal weight, zero bias (when it has one).
void init_linear(const torch::nn::Linear& layer);

// Xavier-normal weight_ih/weight_hh of every layer, zero biases except the forget-gate slice:
// torch adds bias_ih and bias_hh, so bias_ih's forget slice is `forget_bias` and bias_hh's is 0,
// making the total forget bias exactly `forget_bias`. Gate order is torch's (input, forget, cell, output).
void init_lstm(const torch::nn::LSTM& lstm, double forget_bias = 1.0);

}  // namespace fist
