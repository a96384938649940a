// fist_bench control-step: one FIST control step (look-up over the pooled demo states, inverse
// model, decoder) at batch 1, the robot-control-loop case; and the batched rate.
#include <algorithm>
#include <chrono>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "benchmarks.h"
#include "fist/agents/pooled_demos.h"
#include "fist/agents/export_networks.h"
#include "fist/cli/args.h"
#include "fist/common/atomic_file.h"
#include "fist/tasks/pointmaze/maze_data.h"
#include "fist/models/torch_setup.h"

namespace fist::bench {

int control_step_benchmark(const cli::Argv& argv) {
  cli::Args args("fist_bench control-step [--steps N] [--batch B] [--json FILE]",
                 "Times FIST control steps on PointMaze-shaped networks (authors' maze shapes) over 10 "
                 "generated Left demos: median and p99 microseconds per step at batch 1, and steps/s batched.");
  args.option("steps", "20000", "timed steps at batch 1")
      .option("batch", "100", "environments per batched step")
      .option("distance", "learned", "learned or euclidean look-up")
      .option("json", "", "write results as JSON to this file")
      .flag("half", "store the networks' weights in half precision");
  if (!args.parse(argv)) return 0;
  set_torch_threads(1);
  seed_torch(0);
  auto model = SkillModel(SkillModelConfig::maze(4, 2));
  auto distance = DistanceModel(DistanceModelConfig::for_state_dim(4));
  model->eval();
  MazeDemoConfig dc;
  const Dataset demos = generate_maze_demos(MazeLayout::builtin("large"), maze_region("left").target, dc);
  FistPolicyOptions o;
  o.distance = args.str("distance") == "euclidean" ? LookupDistance::Euclidean : LookupDistance::Learned;
  const int64_t batch = args.integer("batch");
  o.max_batch = batch;
  o.half_precision_weights = args.is_set("half");
  FistPolicy policy(export_fist_networks(*model, distance.get()), pooled_demos(demos), o);

  using clock = std::chrono::steady_clock;
  const int64_t steps = args.integer("steps");
  std::vector<double> micros(static_cast<size_t>(steps));
  double obs[4] = {1.0, 1.0, 0.0, 0.0}, action[2];
  Rng rng(0);
  for (int64_t t = 0; t < steps; ++t) {
    obs[0] = rng.uniform(0, 7);
    obs[1] = rng.uniform(0, 10);
    const auto t0 = clock::now();
    policy.act(obs, action);
    micros[static_cast<size_t>(t)] = std::chrono::duration<double, std::micro>(clock::now() - t0).count();
  }
  std::sort(micros.begin(), micros.end());
  const double median = micros[micros.size() / 2], p99 = micros[micros.size() * 99 / 100];

  // Where the time goes: each exported network alone at batch 1.
  FistNetworks nets = export_fist_networks(*model, distance.get());
  if (o.half_precision_weights)
    for (DenseNetwork* net : {&nets.decoder, &nets.inverse, &nets.distance_encoder}) net->use_half_precision_weights();
  auto time_network = [&](const DenseNetwork& net) {
    std::vector<float> in(static_cast<size_t>(net.input_dim()), 0.5f), out(static_cast<size_t>(net.output_dim())),
        scratch(static_cast<size_t>(net.scratch_floats(1)));
    std::vector<double> t(2000);
    for (auto& v : t) {
      const auto t0 = clock::now();
      net.forward(in.data(), 1, out.data(), scratch.data());
      v = std::chrono::duration<double, std::micro>(clock::now() - t0).count();
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  const double inverse_us = time_network(nets.inverse), decoder_us = time_network(nets.decoder),
               embed_us = time_network(nets.distance_encoder);

  std::vector<double> obs_b(static_cast<size_t>(4 * batch)), act_b(static_cast<size_t>(2 * batch));
  for (auto& v : obs_b) v = rng.uniform(0, 7);
  const int64_t rounds = std::max<int64_t>(1, steps / batch);
  const auto t1 = clock::now();
  for (int64_t r = 0; r < rounds; ++r) policy.act_batch(batch, obs_b.data(), act_b.data());
  const double batched = rounds * batch / std::chrono::duration<double>(clock::now() - t1).count();
  std::printf("control step over %lld pooled demo states (%s look-up): median %.2f us, p99 %.2f us at batch 1; "
              "%.0f steps/s at batch %lld (%s weights)\n",
              static_cast<long long>(policy.demo_state_count()), args.str("distance").c_str(), median, p99, batched,
              static_cast<long long>(batch), o.half_precision_weights ? "half" : "float");
  std::printf("median per network at batch 1: inverse %.2f us, decoder %.2f us, distance encoder %.2f us "
              "(the rest of a step is the scan over the pooled demo states)\n",
              inverse_us, decoder_us, embed_us);
  if (!args.str("json").empty()) {
    nlohmann::json j = {{"benchmark", "control-step"}, {"demo_states", policy.demo_state_count()},
                        {"distance", args.str("distance")}, {"median_us", median}, {"p99_us", p99},
                        {"batch", batch}, {"batched_steps_per_second", batched},
                        {"half_precision_weights", o.half_precision_weights},
                        {"inverse_us", inverse_us}, {"decoder_us", decoder_us}, {"distance_encoder_us", embed_us}};
    write_text_atomically(args.str("json"), j.dump(2) + "\n");
  }
  return 0;
}

}  // namespace fist::bench
