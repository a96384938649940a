#pragma once
// Where a process stands in a data-parallel run, from the environment (docs/design.md, Training
// across processes). Torch-free, for the commands that only need to know.
#include <string>

namespace fist {

struct DataParallelSettings {
  int rank = 0, world_size = 1, local_rank = 0;
  std::string master_addr;
  int master_port = 0;
  double timeout_seconds = 30;  // a collective that waits longer (a rank hung or gone) is an error
  // BatchNorm over the global batch (true: N processes of B rows train as one of N * B, at two
  // round trips between the processes per BatchNorm layer and step) or over each process's own rows
  // (PyTorch DistributedDataParallel's default: faster where round trips are slow, not equal).
  bool global_batch_norm = true;
};

// The settings the environment gives (FIST_DIST_TIMEOUT: seconds; FIST_DIST_BATCHNORM: global or
// local); world_size 1 when WORLD_SIZE is unset or 1. In a Slurm step with MASTER_ADDR (and
// MASTER_PORT) set, SLURM_NTASKS, SLURM_PROCID and SLURM_LOCALID stand in for WORLD_SIZE, RANK and
// LOCAL_RANK where those are unset. A malformed or missing variable is an error naming it.
DataParallelSettings data_parallel_settings_from_environment();

}  // namespace fist
