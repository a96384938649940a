#pragma once
// The seeds of `fist reproduce --jobs` in worker processes: each worker is the same command for
// its share of the seeds, writing its results to a file the starting process merges in seed order,
// so that the results are those of one process to the bit.
#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fist/experiments/reproduction.h"

namespace fist {

// A child process running `argv` (argv[0] a path) with its stdout and stderr in `log_path`; killed
// if this object is destroyed before wait(), and when this process dies.
class WorkerProcess {
 public:
  WorkerProcess(const std::vector<std::string>& argv, const std::string& log_path);
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;
  ~WorkerProcess();
  // The exit status; 128 + the signal when a signal ended it.
  int wait();

 private:
  pid_t pid_ = -1;
};

struct SeedWorker {
  std::vector<uint64_t> seeds;
  std::string result_file, log;  // <out_dir>/worker<k>.<pid of the starting process>.json and .log
  std::unique_ptr<WorkerProcess> process;
};

// Shares `seeds` among min(jobs, seeds) processes (seed i to process i mod jobs): returns this
// process's share and starts a worker for each other one (`o.worker_command` on `experiment_file`).
std::vector<uint64_t> start_seed_workers(const ReproductionOptions& o, const std::string& experiment_file,
                                         const std::vector<uint64_t>& seeds, const std::string& out_dir,
                                         std::vector<SeedWorker>& workers);
// Waits for `w` and returns the results it handed over; throws fist::Error with the end of its log
// when it failed. `who` names the run in errors.
nlohmann::json wait_for_worker(SeedWorker& w, const std::string& who);
// `theirs` (a worker's methods) merged into `result`'s, every method's seeds in seed order.
void merge_worker_methods(VariantResult& result, const VariantResult& theirs, const std::string& result_file);

}  // namespace fist
