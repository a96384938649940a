#include "fist/experiments/seed_workers.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <utility>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"

namespace fist {
namespace fs = std::filesystem;

WorkerProcess::WorkerProcess(const std::vector<std::string>& argv, const std::string& log_path) {
  if (argv.empty()) throw Error("a worker process needs a command");
  std::vector<char*> args;  // built before fork: the child only calls what is safe after it
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log < 0) throw Error(log_path + ": cannot create a worker's log: " + std::strerror(errno));
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) {
    const int e = errno;
    ::close(log);
    throw Error(std::string("cannot start a worker process: ") + std::strerror(e));
  }
  if (pid_ == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);
    ::dup2(log, STDOUT_FILENO);
    ::dup2(log, STDERR_FILENO);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::close(log);
}

WorkerProcess::~WorkerProcess() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGTERM);
  while (::waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
  }
}

int WorkerProcess::wait() {
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0)
    if (errno != EINTR) throw Error(std::string("waiting for a worker process: ") + std::strerror(errno));
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

namespace {

// The last `chars` characters of a text file ("" when unreadable), for an error message.
std::string file_tail(const std::string& path, size_t chars) {
  try {
    const std::string text = read_text_file(path);
    return text.size() <= chars ? text : "..." + text.substr(text.size() - chars);
  } catch (const std::exception&) {
    return "";
  }
}

}  // namespace

std::vector<uint64_t> start_seed_workers(const ReproductionOptions& o, const std::string& experiment_file,
                                         const std::vector<uint64_t>& seeds, const std::string& out_dir,
                                         std::vector<SeedWorker>& workers) {
  const size_t jobs = std::min(static_cast<size_t>(o.jobs), seeds.size());
  workers.resize(jobs - 1);
  std::vector<uint64_t> own;
  for (size_t i = 0; i < seeds.size(); ++i) (i % jobs == 0 ? own : workers[i % jobs - 1].seeds).push_back(seeds[i]);
  for (size_t k = 0; k < workers.size(); ++k) {
    SeedWorker& w = workers[k];
    // Named by this process too: two commands on one work directory each have their workers.
    const std::string name = out_dir + "/worker" + std::to_string(k + 1) + "." + std::to_string(::getpid());
    w.result_file = name + ".json";
    w.log = name + ".log";
    fs::remove(w.result_file);
    w.process = std::make_unique<WorkerProcess>(o.worker_command(experiment_file, w.seeds, w.result_file), w.log);
    if (o.progress)
      std::fprintf(stderr, "== %s: seed %s in worker process %zu (its progress: %s)\n", o.variant.c_str(),
                   seed_list(w.seeds).c_str(), k + 1, w.log.c_str());
  }
  return own;
}

nlohmann::json wait_for_worker(SeedWorker& w, const std::string& who) {
  const int status = w.process->wait();
  if (status != 0 || !fs::exists(w.result_file))
    throw Error(who + ": the worker process for seed " + seed_list(w.seeds) + " failed (exit status " +
                std::to_string(status) + "); the end of its log, " + w.log + ":\n" + file_tail(w.log, 2000));
  try {
    return nlohmann::json::parse(read_text_file(w.result_file));
  } catch (const nlohmann::json::exception& e) {
    throw Error(w.result_file + ": a worker's results are unreadable: " + e.what());
  }
}

void merge_worker_methods(VariantResult& result, const VariantResult& part, const std::string& result_file) {
  for (const MethodResult& theirs : part.methods) {
    auto mine = std::find_if(result.methods.begin(), result.methods.end(),
                             [&](const MethodResult& m) { return m.method == theirs.method; });
    if (mine == result.methods.end())
      throw Error(result_file + ": results of method '" + theirs.method + "', which this run did not ask for");
    std::vector<std::pair<uint64_t, std::vector<EvaluationSummary>>> by_seed;
    for (size_t i = 0; i < mine->seeds.size(); ++i) by_seed.emplace_back(mine->seeds[i], mine->per_seed[i]);
    for (size_t i = 0; i < theirs.seeds.size(); ++i) by_seed.emplace_back(theirs.seeds[i], theirs.per_seed[i]);
    std::sort(by_seed.begin(), by_seed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    mine->seeds.clear();
    mine->per_seed.clear();
    for (auto& [seed, summaries] : by_seed) mine->seeds.push_back(seed), mine->per_seed.push_back(std::move(summaries));
    mine->seconds += theirs.seconds;
    fill_across_seeds(*mine);
  }
}

}  // namespace fist
