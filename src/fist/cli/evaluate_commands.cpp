// `fist evaluate pointmaze`: the paper's evaluation protocol for a trained FIST agent (or the
// waypoint oracle), with any look-up, sampling and re-selection setting.
#include <cstdio>
#include <memory>

#include "fist/agents/export_networks.h"
#include "fist/agents/oracle_policy.h"
#include "fist/cli/args.h"
#include "fist/cli/commands.h"
#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/data/hdf5_io.h"
#include "fist/evaluation/maze_evaluation.h"
#include "fist/training/distance_trainer.h"
#include "fist/training/skill_trainer.h"

namespace fist::cli {
namespace {

int pointmaze_command(const Argv& argv) {
  Args args("fist evaluate pointmaze --demos FILE --out DIR (--skills MODEL | --oracle) [options]",
            "Evaluates a policy on PointMaze as the paper does: fixed start states from a seed, each run several "
            "times, cap 2000 steps; writes eval.json, eval.csv and rollouts.png to --out.");
  args.required("demos", "the demonstrations (HDF5) whose states the look-up pools")
      .required("out", "output directory")
      .option("skills", "", "fine-tuned skill model (model.pt from fist train skills / fist finetune)")
      .option("distance-model", "", "distance model (model.pt from fist train distance); needed for --lookup learned")
      .option("lookup", "learned", "learned (||h(s) - h(s')||^2) or euclidean")
      .option("region", "left", "left, right or bottom: the target cell")
      .option("target", "", "X,Y target instead of the region's")
      .option("layout", "large", "maze the evaluation runs in")
      .option("data-layout", "", "hatch the cells this layout walls off in the picture")
      .option("starts", "10", "fixed start states drawn from --seed, or 'demos': the demos' first states")
      .option("runs", "10", "runs of every start")
      .option("max-steps", "2000", "episode cap")
      .option("seed", "0", "seed of the start states and of the policy's sampling")
      .option("horizon", "10", "look-ahead H along the demo")
      .option("reselect", "1", "env steps between skill re-selections (k)")
      .flag("mean-z", "use the inverse model's mean instead of sampling z")
      .flag("half-weights", "store the networks' weights in half precision (the control loop's fast path)")
      .flag("oracle", "evaluate the waypoint oracle (no action noise) instead of a FIST agent")
      .flag("quiet", "no progress line");
  if (!args.parse(argv)) return 0;
  const auto layout = MazeLayout::resolve(args.str("layout"));
  const Dataset demos = read_dataset(args.str("demos"));
  MazeEvaluationConfig ec;
  if (args.str("starts") == "demos")
    ec.given_starts = demo_start_states(demos);
  else
    ec.starts = static_cast<int>(args.integer("starts"));
  ec.runs = static_cast<int>(args.integer("runs"));
  ec.max_steps = static_cast<int>(args.integer("max-steps"));
  ec.seed = args.seed("seed");
  if (args.given("target")) {
    ec.target = args.point("target");
  } else {
    const auto& t = maze_region(args.str("region")).target;
    ec.target = {double(t.row), double(t.col)};
  }
  const int64_t batch = int64_t(ec.given_starts.empty() ? ec.starts : ec.given_starts.size()) * ec.runs;
  std::unique_ptr<BatchPolicy> policy;
  if (args.is_set("oracle")) {
    policy = std::make_unique<OraclePolicy>(layout, ec.target, batch);
  } else {
    if (args.str("skills").empty()) throw Error("give --skills MODEL (or --oracle)");
    FistPolicyOptions o;
    o.horizon = args.integer("horizon");
    o.reselect_every = static_cast<int>(args.integer("reselect"));
    o.sample_z = !args.is_set("mean-z");
    o.half_precision_weights = args.is_set("half-weights");
    o.max_batch = batch;
    const std::string lookup = args.str("lookup");
    if (lookup != "learned" && lookup != "euclidean")
      throw Error("--lookup must be learned or euclidean, got '" + lookup + "'");
    o.distance = lookup == "learned" ? LookupDistance::Learned : LookupDistance::Euclidean;
    auto model = load_skill_model(args.str("skills"));
    DistanceModel distance{nullptr};
    if (o.distance == LookupDistance::Learned) {
      if (args.str("distance-model").empty()) throw Error("--lookup learned needs --distance-model MODEL");
      distance = load_distance_model(args.str("distance-model"));
    }
    policy = std::make_unique<FistPolicy>(export_fist_networks(*model, distance ? distance.get() : nullptr), demos,
                                          split_episodes(demos), o);
  }
  Progress progress("evaluate", batch, "episodes", !args.is_set("quiet"));
  const MazeEvaluation ev = evaluate_maze(layout, *policy, ec, &progress);
  progress.finish();
  const std::string dir = args.str("out");
  write_evaluation(ev, dir + "/eval.json", dir + "/eval.csv");
  std::unique_ptr<MazeLayout> data_layout;
  if (!args.str("data-layout").empty()) data_layout = std::make_unique<MazeLayout>(MazeLayout::resolve(args.str("data-layout")));
  char title[160];
  std::snprintf(title, sizeof title, "%s: success %.2f, mean length %.1f", args.is_set("oracle") ? "waypoint oracle" : "FIST",
                ev.summary.success_rate, ev.summary.mean_length);
  render_rollouts_png(layout, data_layout.get(), demos, ev, title, dir + "/rollouts.png");
  std::printf("mean length %.2f +- %.2f, success %.2f +- %.2f over %d episodes (%.0f env steps/s); written to %s\n",
              ev.summary.mean_length, ev.summary.length_stderr, ev.summary.success_rate, ev.summary.success_std,
              ev.summary.episodes, ev.wall_seconds > 0 ? ev.env_steps / ev.wall_seconds : 0.0, dir.c_str());
  return 0;
}

}  // namespace

int evaluate_command(const Argv& argv) {
  return dispatch("fist evaluate", {{"pointmaze", "evaluate a FIST agent or the oracle on PointMaze", pointmaze_command}},
                  argv);
}

}  // namespace fist::cli
