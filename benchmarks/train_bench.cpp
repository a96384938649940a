// `fist_bench train`: full skill-model training steps per second (sample a batch of windows from an
// in-memory dataset through the window sampler, forward, loss, backward, optimiser step), for the
// PointMaze and Kitchen shapes (docs/design.md, Skill model and losses). Reports training windows/s and where the time goes.
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sys/resource.h>
#include <ctime>

#include "benchmarks.h"
#include "fist/cli/args.h"
#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/rng.h"
#include "fist/models/allocator.h"
#include "fist/training/batches.h"
#include "fist/models/radam.h"
#include "fist/models/skill_model.h"
#include "fist/models/torch_setup.h"
#include "fist/training/window_sampler.h"

namespace fist::bench {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// CPU seconds of this process: on a shared machine, windows per CPU-second shows what the code
// does independently of how much of the core other jobs took.
double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

long minor_page_faults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// Smooth random-walk states and bounded random actions, cut into fixed-length episodes: the
// content does not matter for speed, only the shapes and the memory access pattern.
Dataset synthetic_dataset(int64_t rows, int64_t state_dim, int64_t action_dim, int64_t episode_length,
                          uint64_t seed) {
  Dataset data;
  data.observations = Array2D(rows, state_dim);
  data.actions = Array2D(rows, action_dim);
  data.rewards.assign(static_cast<size_t>(rows), 0.0);
  data.terminals.assign(static_cast<size_t>(rows), 0);
  data.timeouts.assign(static_cast<size_t>(rows), 0);
  Rng rng(seed);
  for (int64_t t = 0; t < rows; ++t) {
    for (int64_t j = 0; j < action_dim; ++j) data.actions.at(t, j) = rng.uniform(-1.0, 1.0);
    for (int64_t j = 0; j < state_dim; ++j)
      data.observations.at(t, j) = (t % episode_length == 0) ? rng.normal() : data.observations.at(t - 1, j) + 0.05 * rng.normal();
    if ((t + 1) % episode_length == 0) data.timeouts[static_cast<size_t>(t)] = 1;
  }
  return data;
}

}  // namespace

int train_benchmark(const cli::Argv& argv) {
  cli::Args args("fist_bench train [--shape pointmaze|kitchen] [--threads N] [--steps N] [--json FILE]",
                 "Skill-model training speed: full steps (sample, forward, loss, backward, optimiser) on a "
                 "synthetic in-memory dataset; reports training windows per second.");
  args.option("shape", "pointmaze",
              "pointmaze (S=4, A=2, batch 1024, maze preset) or kitchen (S=60, A=9, batch 128, kitchen preset)")
      .option("threads", "1", "torch intra-op threads")
      .option("steps", "20", "timed training steps")
      .option("warmup", "3", "untimed steps first (allocator and BLAS warm-up)")
      .option("batch", "0", "windows per batch; 0 = the shape's batch")
      .option("optimizer", "radam", "radam (the authors' code) or adam")
      .option("prior-loss", "detached_nll", "detached_nll or analytic_kl")
      .option("seed", "0", "seed for data, initialisation and sampling")
      .option("json", "", "also write the results to this JSON file")
      .flag("default-malloc", "keep glibc's default heap settings (to measure what the tuning buys)");
  if (!args.parse(argv)) return 0;

  if (!args.is_set("default-malloc") && !keep_freed_memory_for_reuse())
    std::fprintf(stderr, "train: could not tune the heap; timings include page-fault costs\n");
  const std::string shape = args.str("shape");
  SkillModelConfig config;
  int64_t batch_size = 0, rows = 0, episode_length = 0;
  WindowSampling sampling = WindowSampling::UniformWindow;
  if (shape == "pointmaze") {
    config = SkillModelConfig::maze(4, 2);
    batch_size = 1024;
    rows = 200000;
    episode_length = 1000;
  } else if (shape == "kitchen") {
    config = SkillModelConfig::kitchen(60, 9);
    batch_size = 128;
    rows = 56000;
    episode_length = 280;
    sampling = WindowSampling::UniformEpisode;
  } else {
    throw Error("--shape must be pointmaze or kitchen, got '" + shape + "'");
  }
  if (args.integer("batch") > 0) batch_size = args.integer("batch");
  config.prior_loss = prior_loss_from_string(args.str("prior-loss"));
  const int64_t steps = args.integer("steps"), warmup = args.integer("warmup");
  if (steps < 1 || warmup < 0) throw Error("--steps must be >= 1 and --warmup >= 0");
  const int threads = static_cast<int>(args.integer("threads"));
  set_torch_threads(threads);
  const uint64_t seed = args.seed("seed");
  seed_torch(seed);

  const Dataset data = synthetic_dataset(rows, config.state_dim, config.action_dim, episode_length, seed);
  const WindowSampler sampler(data, split_episodes(data), WindowSamplerOptions{10, sampling});
  SkillModel model(config);
  model->train();
  std::unique_ptr<torch::optim::Optimizer> optimizer;
  const std::string optimizer_name = args.str("optimizer");
  if (optimizer_name == "radam")
    optimizer = std::make_unique<RAdam>(model->parameters(), RAdamOptions(1e-3));
  else if (optimizer_name == "adam")
    optimizer = std::make_unique<torch::optim::Adam>(model->parameters(), torch::optim::AdamOptions(1e-3));
  else
    throw Error("--optimizer must be radam or adam, got '" + optimizer_name + "'");

  Rng rng(derive_seed(seed, 1));
  double t_sample = 0, t_forward = 0, t_backward = 0, t_optimizer = 0;
  double last_loss = 0;
  const auto run_step = [&](bool timed) {
    auto t0 = Clock::now();
    const SkillBatch batch = sample_skill_batch(sampler, rng, batch_size);
    const double a = seconds_since(t0);
    t0 = Clock::now();
    const SkillLosses losses = model->loss(batch);
    const double b = seconds_since(t0);
    t0 = Clock::now();
    optimizer->zero_grad();
    losses.total.backward();
    const double c = seconds_since(t0);
    t0 = Clock::now();
    optimizer->step();
    const double d = seconds_since(t0);
    last_loss = losses.total.item<double>();
    if (timed) {
      t_sample += a;
      t_forward += b;
      t_backward += c;
      t_optimizer += d;
    }
  };
  for (int64_t s = 0; s < warmup; ++s) run_step(false);
  const auto start = Clock::now();
  const double cpu_start = process_cpu_seconds();
  const long faults_start = minor_page_faults();
  for (int64_t s = 0; s < steps; ++s) run_step(true);
  const double total = seconds_since(start);
  const double cpu_total = process_cpu_seconds() - cpu_start;
  const double faults_per_step = static_cast<double>(minor_page_faults() - faults_start) / static_cast<double>(steps);
  if (!std::isfinite(last_loss)) throw Error("training loss became non-finite");

  const double windows_per_second = static_cast<double>(steps * batch_size) / total;
  const double windows_per_cpu_second = static_cast<double>(steps * batch_size) / cpu_total;
  std::printf(
      "train %s: %.0f windows/s, %.0f per CPU-second (batch %lld, %lld steps, %d thread%s, %s, %lld parameters; "
      "per step %.1f ms: sample %.1f, forward %.1f, backward %.1f, optimiser %.1f; %.0f page faults/step; "
      "final loss %.4f)\n",
      shape.c_str(), windows_per_second, windows_per_cpu_second, static_cast<long long>(batch_size),
      static_cast<long long>(steps), threads,
      threads == 1 ? "" : "s", optimizer_name.c_str(), static_cast<long long>(parameter_count(*model)),
      1e3 * total / steps, 1e3 * t_sample / steps, 1e3 * t_forward / steps, 1e3 * t_backward / steps,
      1e3 * t_optimizer / steps, faults_per_step, last_loss);
  if (!args.str("json").empty()) {
    nlohmann::json out = {{"benchmark", "train"},
                          {"shape", shape},
                          {"batch", batch_size},
                          {"steps", steps},
                          {"threads", threads},
                          {"optimizer", optimizer_name},
                          {"prior_loss", prior_loss_name(config.prior_loss)},
                          {"parameters", parameter_count(*model)},
                          {"windows_per_second", windows_per_second},
                          {"windows_per_cpu_second", windows_per_cpu_second},
                          {"minor_page_faults_per_step", faults_per_step},
                          {"seconds_per_step", total / steps},
                          {"sample_seconds_per_step", t_sample / steps},
                          {"forward_seconds_per_step", t_forward / steps},
                          {"backward_seconds_per_step", t_backward / steps},
                          {"optimizer_seconds_per_step", t_optimizer / steps},
                          {"final_loss", last_loss}};
    write_text_atomically(args.str("json"), out.dump(2) + "\n");
  }
  return 0;
}

}  // namespace fist::bench
