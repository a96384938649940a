#pragma once
// Data-parallel training over PyTorch's c10d (docs/design.md, Training across processes): N
// processes, each computing its shard of every global batch, gradients averaged by an all-reduce
// (Gloo), the same optimiser step everywhere. Rendezvous comes from the conventional environment
// variables (MASTER_ADDR, MASTER_PORT, RANK, WORLD_SIZE, LOCAL_RANK), so torchrun, a Slurm step or
// plain variables start it; without them (or with WORLD_SIZE 1) training is single-process.
//
// Every process samples the whole global batch from the same generator and keeps its rows, so the
// union of the shards is what one process with the global batch would draw, and every process's
// generator stays in step (a checkpoint from rank 0 resumes them all).
#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fist/models/cross_process.h"
#include "fist/training/data_parallel_settings.h"

namespace fist {

class DataParallel final : public CrossProcess {
 public:
  // Rendezvous with the other processes: on one host (master_addr a loopback address) in a file of
  // a private folder, with no port open to other hosts; else at the TCP store rank 0 serves on
  // master_port (every interface, unauthenticated, as PyTorch's).
  explicit DataParallel(const DataParallelSettings& settings);
  ~DataParallel() override;

  int rank() const override { return settings_.rank; }
  int world_size() const override { return settings_.world_size; }
  bool is_main() const { return settings_.rank == 0; }
  bool global_batch_norm() const { return settings_.global_batch_norm; }

  torch::Tensor sum(const torch::Tensor& local) override;
  torch::Tensor gather_rows(const torch::Tensor& local) override;

  // This process's rows of a global batch: [rank * n, (rank + 1) * n) of world_size * n rows.
  torch::Tensor shard(const torch::Tensor& global) const;
  // Averages the gradients of `parameters` (those with one) over the processes, in place.
  void average_gradients(const std::vector<torch::Tensor>& parameters);
  // Averages logged scalars over the processes, so that every process logs and checks the same.
  void average_values(std::vector<std::pair<std::string, double>>& values);
  // Copies rank 0's parameters and buffers to every process.
  void broadcast_module(torch::nn::Module& module);
  // Waits until every process gets here.
  void barrier();

  // The plain collectives (no autograd): `tensor` summed over the processes in place, and every
  // process's `tensor` in rank order. `what` names the collective in errors.
  void all_reduce_in_place(torch::Tensor& tensor, const char* what);
  std::vector<torch::Tensor> all_gather(const torch::Tensor& tensor, const char* what);

 private:
  // Runs a collective; a failure (a rank gone or hung) becomes fist::Error naming the ranks that no
  // longer answer.
  void run_collective(const char* what, const std::function<void()>& collective);
  [[noreturn]] void fail(const char* what, const std::string& reason);
  struct Group;
  DataParallelSettings settings_;
  std::string rendezvous_;  // where the processes met: host:port, or the file on one host
  std::unique_ptr<Group> group_;
};

// The process-wide group, set up on first use from the environment (null when single-process):
// one rendezvous per process, however many models it trains.
std::shared_ptr<DataParallel> data_parallel();

}  // namespace fist
