#pragma once
// Sums and gathers across the processes of a data-parallel run, differentiably (the backward pass
// combines the gradients the same way), so that the layers whose forward pass reads the whole
// batch (BatchNorm's statistics, InfoNCE's negatives) compute over the global batch: N processes
// with B rows each give what one process with N * B rows gives. training/data_parallel.h
// implements it over PyTorch's c10d.
#include <torch/torch.h>

#include <memory>

namespace fist {

class CrossProcess {
 public:
  virtual ~CrossProcess() = default;
  virtual int rank() const = 0;
  virtual int world_size() const = 0;
  // The elementwise sum of `local` (the same shape in every process) over every process.
  virtual torch::Tensor sum(const torch::Tensor& local) = 0;
  // Every process's `local` [n, ...] (the same n everywhere) stacked in rank order: [world * n, ...].
  virtual torch::Tensor gather_rows(const torch::Tensor& local) = 0;
};

// BatchNorm1d in training mode over the rows of every process (each holding as many): the global
// batch's mean and (biased) variance normalise, its unbiased variance updates the running
// statistics, as torch::nn::BatchNorm1d does for one process holding every row.
torch::Tensor global_batch_norm(const torch::Tensor& x, torch::nn::BatchNorm1dImpl& norm, CrossProcess& group);

}  // namespace fist
