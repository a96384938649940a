#include "fist/training/data_parallel.h"

#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>

#include "fist/common/error.h"

namespace fist {

namespace {

std::string variable(const char* name) {
  const char* value = std::getenv(name);
  return value ? std::string(value) : std::string();
}

// RANK, else (in a Slurm step that names MASTER_ADDR) Slurm's own variable for it.
const char* rank_variable(const char* conventional, const char* slurm) {
  if (!variable(conventional).empty() || variable("MASTER_ADDR").empty() || variable(slurm).empty()) return conventional;
  return slurm;
}

int64_t integer_variable(const char* name, int64_t min, int64_t max) {
  const std::string text = variable(name);
  if (text.empty())
    throw Error(std::string("data-parallel training: ") + name + " is not set (with WORLD_SIZE above 1, set RANK, "
                "WORLD_SIZE, MASTER_ADDR and MASTER_PORT, as torchrun does)");
  size_t used = 0;
  int64_t value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || value < min || value > max)
    throw Error(std::string("data-parallel training: ") + name + "='" + text + "' is not an integer in " +
                std::to_string(min) + ".." + std::to_string(max));
  return value;
}

DataParallel* group_of(int64_t handle) { return reinterpret_cast<DataParallel*>(handle); }

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

// This user's private folder for rendezvous files: $XDG_RUNTIME_DIR/fist, else /tmp/fist-<uid>;
// made 0700, and refused unless it is a real directory of this user that no one else can enter
// (another user's folder or link there could read or plant the rendezvous).
std::string private_rendezvous_dir() {
  // $XDG_RUNTIME_DIR only where it exists and is this user's: a scheduler (sbatch, sudo, cron) may
  // pass on a variable whose folder exists on the submitting host only.
  const std::string runtime = variable("XDG_RUNTIME_DIR");
  struct stat runtime_stat {};
  const bool runtime_usable = !runtime.empty() && ::stat(runtime.c_str(), &runtime_stat) == 0 &&
                              S_ISDIR(runtime_stat.st_mode) && runtime_stat.st_uid == ::geteuid();
  const std::string dir = runtime_usable ? runtime + "/fist" : "/tmp/fist-" + std::to_string(::geteuid());
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST)
    throw Error("data-parallel training: cannot create the rendezvous folder " + dir + ": " + std::strerror(errno));
  struct stat st {};
  if (::lstat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != ::geteuid() || (st.st_mode & 077) != 0)
    throw Error("data-parallel training: the rendezvous folder " + dir +
                " must be a directory of this user that only it can open (mode 0700), and it is not");
  return dir;
}

// Holds a shared lock on the rendezvous file's lock for the process's part in the run. The first
// process to come takes it exclusively first: with nobody else holding it, no live run uses the
// rendezvous file, and what a killed or finished run left behind is removed (the store would hold
// that run's addresses). The kernel drops the lock when the process ends, however it ends.
int join_rendezvous_file(const std::string& store_path) {
  const std::string lock_path = store_path + ".lock";
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0) throw Error("data-parallel training: cannot open " + lock_path + ": " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
    std::remove(store_path.c_str());
    std::remove((store_path + ".members").c_str());
  }
  while (::flock(fd, LOCK_SH) != 0) {
    if (errno == EINTR) continue;
    const int e = errno;
    ::close(fd);
    throw Error("data-parallel training: cannot lock " + lock_path + ": " + std::strerror(e));
  }
  return fd;
}

// Counts this process into the run of the rendezvous file (its ".members" file, under a lock of
// its own) and returns how many have joined: more than the world size means a second run shares
// the port (a TCP store refuses a second server on a port; a file takes anyone).
int64_t join_members(const std::string& store_path) {
  const std::string path = store_path + ".members";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0 || ::flock(fd, LOCK_EX) != 0) {
    const int e = errno;
    if (fd >= 0) ::close(fd);
    throw Error("data-parallel training: cannot open and lock " + path + ": " + std::strerror(e));
  }
  char text[32] = {0};
  const ssize_t got = ::pread(fd, text, sizeof text - 1, 0);
  const int64_t count = (got > 0 ? std::strtoll(text, nullptr, 10) : 0) + 1;
  const std::string updated = std::to_string(count) + "\n";
  const bool written = ::ftruncate(fd, 0) == 0 &&
                       ::pwrite(fd, updated.data(), updated.size(), 0) == static_cast<ssize_t>(updated.size());
  const int e = errno;
  ::close(fd);
  if (!written) throw Error("data-parallel training: cannot write " + path + ": " + std::strerror(e));
  return count;
}

// y = sum over processes of x; the gradient of x is the sum over processes of y's gradients
// (every process's loss reads y).
struct AllReduceSum : public torch::autograd::Function<AllReduceSum> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, int64_t handle);
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads);
};

// y = every process's x stacked in rank order; x's gradient is its rows of the summed gradients.
struct AllGatherRows : public torch::autograd::Function<AllGatherRows> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, int64_t handle);
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads);
};

}  // namespace

struct DataParallel::Group {
  int rendezvous_lock = -1;  // one host: the shared lock on the rendezvous file (join_rendezvous_file)
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> gloo;
  ~Group() {
    gloo.reset();
    store.reset();
    if (rendezvous_lock >= 0) ::close(rendezvous_lock);
  }
};

DataParallelSettings data_parallel_settings_from_environment() {
  DataParallelSettings s;
  const char* world_name = rank_variable("WORLD_SIZE", "SLURM_NTASKS");
  if (variable(world_name).empty()) return s;
  s.world_size = static_cast<int>(integer_variable(world_name, 1, 1 << 20));
  if (s.world_size == 1) return s;
  s.rank = static_cast<int>(integer_variable(rank_variable("RANK", "SLURM_PROCID"), 0, s.world_size - 1));
  const char* local_name = rank_variable("LOCAL_RANK", "SLURM_LOCALID");
  s.local_rank = variable(local_name).empty() ? s.rank : static_cast<int>(integer_variable(local_name, 0, 1 << 20));
  s.master_addr = variable("MASTER_ADDR");
  if (s.master_addr.empty())
    throw Error("data-parallel training: MASTER_ADDR is not set (the host of rank 0, which serves the rendezvous)");
  s.master_port = static_cast<int>(integer_variable("MASTER_PORT", 1, 65535));
  const std::string batch_norm = variable("FIST_DIST_BATCHNORM");
  if (!batch_norm.empty() && batch_norm != "global" && batch_norm != "local")
    throw Error("data-parallel training: FIST_DIST_BATCHNORM='" + batch_norm + "' (expected global or local)");
  s.global_batch_norm = batch_norm != "local";
  const std::string timeout = variable("FIST_DIST_TIMEOUT");
  if (!timeout.empty()) {
    char* end = nullptr;
    s.timeout_seconds = std::strtod(timeout.c_str(), &end);
    if (end == timeout.c_str() || *end != '\0' || !(s.timeout_seconds > 0))
      throw Error("data-parallel training: FIST_DIST_TIMEOUT='" + timeout + "' is not a positive number of seconds");
  }
  return s;
}

DataParallel::DataParallel(const DataParallelSettings& settings) : settings_(settings), group_(std::make_unique<Group>()) {
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(settings.timeout_seconds * 1000));
  const std::string who = "rank " + std::to_string(settings.rank) + " of " + std::to_string(settings.world_size);
  // The processes may start minutes apart (a scheduler, a slow disk): the rendezvous waits longer
  // than a collective does.
  const auto rendezvous_timeout = std::max(timeout, std::chrono::milliseconds(300000));
  // On one host (MASTER_ADDR a loopback address) the processes meet in a file of a private folder
  // and open no port another host could reach: libtorch's TCP store listens on every interface
  // and cannot be bound to one. Across hosts the TCP store serves on MASTER_PORT of rank 0's host,
  // unauthenticated, as PyTorch's own: keep it inside a private network.
  const bool loopback = is_loopback(settings.master_addr);
  std::string where = settings.master_addr + ":" + std::to_string(settings.master_port);
  try {
    if (loopback) {
      const std::string path = private_rendezvous_dir() + "/rendezvous-" + std::to_string(settings.master_port);
      where = path;
      group_->rendezvous_lock = join_rendezvous_file(path);
      if (join_members(path) > settings.world_size)
        throw Error("data-parallel training (" + who + "): another run on this host uses MASTER_PORT " +
                    std::to_string(settings.master_port) + " (its processes share " + path +
                    "); give this run another MASTER_PORT");
      group_->store = c10::make_intrusive<c10d::FileStore>(path, settings.world_size);
      group_->store->setTimeout(rendezvous_timeout);
    } else {
      c10d::TCPStoreOptions options;
      options.port = static_cast<uint16_t>(settings.master_port);
      options.isServer = settings.rank == 0;
      options.numWorkers = settings.world_size;
      options.waitWorkers = true;
      options.timeout = rendezvous_timeout;
      group_->store = c10::make_intrusive<c10d::TCPStore>(settings.master_addr, options);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("data-parallel training (" + who + "): rendezvous at " + where + " failed: " + e.what());
  }
  rendezvous_ = where;
  try {
    auto options = c10d::ProcessGroupGloo::Options::create(timeout);
    const std::string interface = variable("GLOO_SOCKET_IFNAME");
    if (!interface.empty())
      options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(interface));
    else if (loopback)
      options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    else
      options->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    group_->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(group_->store, settings.rank, settings.world_size, options);
  } catch (const std::exception& e) {
    throw Error("data-parallel training (" + who + "): connecting the processes (Gloo, rendezvous at " + where +
                ") failed: " + e.what());
  }
}

DataParallel::~DataParallel() = default;

void DataParallel::run_collective(const char* what, const std::function<void()>& collective) {
  try {
    collective();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail(what, e.what());
  }
}

void DataParallel::fail(const char* what, const std::string& reason) {
  // Which ranks still answer: each one that sees the failure says so in the store; those that
  // have not within a few seconds are named. Across hosts rank 0 serves the TCP store, so when it
  // is gone the store is too; the one-host file store stays.
  const int world = settings_.world_size, me = settings_.rank;
  std::string gone, note;
  try {
    auto& store = *group_->store;
    store.set("fist/failed/" + std::to_string(me), std::vector<uint8_t>{1});
    std::vector<bool> answered(static_cast<size_t>(world), false);
    answered[static_cast<size_t>(me)] = true;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    int missing = world - 1;
    while (missing > 0 && std::chrono::steady_clock::now() < deadline) {
      for (int r = 0; r < world; ++r)
        if (!answered[static_cast<size_t>(r)] && store.check({"fist/failed/" + std::to_string(r)})) {
          answered[static_cast<size_t>(r)] = true;
          --missing;
        }
      if (missing > 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (int r = 0; r < world; ++r)
      if (!answered[static_cast<size_t>(r)]) gone += (gone.empty() ? "" : ", ") + std::to_string(r);
    if (!gone.empty()) gone = (gone.find(',') == std::string::npos ? "rank " : "ranks ") + gone;
  } catch (const std::exception&) {
    gone = "rank 0";
    note = ", and with it the rendezvous store it serves at " + rendezvous_;
  }
  if (gone.empty()) gone = "a rank";
  throw Error("data-parallel training: " + gone + " of " + std::to_string(world) + " stopped answering during " + what +
              note + " (seen by rank " + std::to_string(me) + "; training stops, the last checkpoint is kept): " + reason);
}

torch::Tensor DataParallel::sum(const torch::Tensor& local) {
  return AllReduceSum::apply(local, reinterpret_cast<int64_t>(this));
}

torch::Tensor DataParallel::gather_rows(const torch::Tensor& local) {
  return AllGatherRows::apply(local, reinterpret_cast<int64_t>(this));
}

torch::Tensor DataParallel::shard(const torch::Tensor& global) const {
  const int64_t rows = global.size(0) / settings_.world_size;
  if (rows * settings_.world_size != global.size(0))
    throw Error("data-parallel training: a global batch of " + std::to_string(global.size(0)) +
                " rows does not split into " + std::to_string(settings_.world_size) + " equal shards");
  return global.slice(0, settings_.rank * rows, (settings_.rank + 1) * rows);
}

void DataParallel::all_reduce_in_place(torch::Tensor& tensor, const char* what) {
  std::vector<torch::Tensor> one = {tensor};
  run_collective(what, [&] { group_->gloo->allreduce(one)->wait(); });
}

std::vector<torch::Tensor> DataParallel::all_gather(const torch::Tensor& tensor, const char* what) {
  std::vector<torch::Tensor> input = {tensor.contiguous()};
  std::vector<std::vector<torch::Tensor>> output(1);
  for (int r = 0; r < settings_.world_size; ++r) output[0].push_back(torch::empty_like(input[0]));
  run_collective(what, [&] { group_->gloo->allgather(output, input)->wait(); });
  return output[0];
}

void DataParallel::average_gradients(const std::vector<torch::Tensor>& parameters) {
  std::vector<torch::Tensor> grads, flat_parts;
  for (const auto& p : parameters)
    if (p.grad().defined()) grads.push_back(p.grad());
  if (grads.empty()) return;
  for (const auto& g : grads) flat_parts.push_back(g.reshape({-1}));
  torch::Tensor flat = torch::cat(flat_parts);
  all_reduce_in_place(flat, "the gradient all-reduce");
  flat.div_(settings_.world_size);
  int64_t offset = 0;
  for (auto& g : grads) {
    const int64_t n = g.numel();
    g.copy_(flat.slice(0, offset, offset + n).view_as(g));
    offset += n;
  }
}

void DataParallel::average_values(std::vector<std::pair<std::string, double>>& values) {
  if (values.empty()) return;
  torch::Tensor t = torch::empty({static_cast<int64_t>(values.size())}, torch::kFloat64);
  double* w = t.data_ptr<double>();
  for (size_t i = 0; i < values.size(); ++i) w[i] = values[i].second;
  all_reduce_in_place(t, "the loss all-reduce");
  for (size_t i = 0; i < values.size(); ++i) values[i].second = w[i] / settings_.world_size;
}

void DataParallel::broadcast_module(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> tensors = module.parameters();
  for (const auto& b : module.buffers()) tensors.push_back(b);
  for (auto& t : tensors) {
    std::vector<torch::Tensor> one = {t};
    run_collective("the parameter broadcast", [&] { group_->gloo->broadcast(one)->wait(); });
  }
}

void DataParallel::barrier() {
  run_collective("a barrier", [&] { group_->gloo->barrier()->wait(); });
}

namespace {

torch::Tensor AllReduceSum::forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, int64_t handle) {
  ctx->saved_data["group"] = handle;
  torch::Tensor y = x.detach().clone().contiguous();
  group_of(handle)->all_reduce_in_place(y, "a batch-statistics all-reduce");
  return y;
}

torch::autograd::variable_list AllReduceSum::backward(torch::autograd::AutogradContext* ctx,
                                                      torch::autograd::variable_list grads) {
  torch::Tensor g = grads[0].clone().contiguous();
  group_of(ctx->saved_data["group"].toInt())->all_reduce_in_place(g, "a batch-statistics gradient all-reduce");
  return {g, torch::Tensor()};
}

torch::Tensor AllGatherRows::forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, int64_t handle) {
  ctx->saved_data["group"] = handle;
  ctx->saved_data["rows"] = x.size(0);
  return torch::cat(group_of(handle)->all_gather(x.detach(), "a row all-gather"));
}

torch::autograd::variable_list AllGatherRows::backward(torch::autograd::AutogradContext* ctx,
                                                       torch::autograd::variable_list grads) {
  DataParallel* group = group_of(ctx->saved_data["group"].toInt());
  const int64_t rows = ctx->saved_data["rows"].toInt();
  torch::Tensor g = grads[0].clone().contiguous();
  group->all_reduce_in_place(g, "a row all-gather's gradient all-reduce");
  return {g.slice(0, group->rank() * rows, (group->rank() + 1) * rows), torch::Tensor()};
}

}  // namespace

std::shared_ptr<DataParallel> data_parallel() {
  static std::mutex mutex;
  static std::shared_ptr<DataParallel> group;
  static bool made = false;
  std::lock_guard<std::mutex> lock(mutex);
  if (!made) {
    const DataParallelSettings settings = data_parallel_settings_from_environment();
    if (settings.world_size > 1) group = std::make_shared<DataParallel>(settings);
    made = true;
  }
  return group;
}

}  // namespace fist
