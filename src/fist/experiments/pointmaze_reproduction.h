#pragma once
// The paper's PointMaze experiment end to end (section 4, Table 4): offline data on a blocked
// layout, demos on the unblocked maze, skill and distance pretraining, fine-tuning on the demos,
// and evaluation of the FIST policy, each stage cached by its settings so a rerun skips what is done.
#include <cstdint>
#include <string>
#include <vector>

#include "fist/evaluation/maze_evaluation.h"
#include "fist/experiments/pointmaze_method.h"

namespace fist {

struct PointMazeBudget {
  std::string name;
  int64_t transitions = 4'000'000;  // offline data
  int64_t skill_steps = 0;          // pretraining steps at batch 1024
  int64_t distance_steps = 0;       // distance pretraining steps at batch 1024
  double finetune_epochs = 50;      // over the demos' windows, batch 128 (the paper)
  int64_t distance_finetune_steps = 0;
  int eval_starts = 10, eval_runs = 10;
};
// "quick": the README's main job (minutes on a laptop-class CPU); "paper": the full setting.
PointMazeBudget pointmaze_budget(const std::string& name);

struct PointMazeReproductionOptions {
  std::string region = "left";
  PointMazeBudget budget;
  std::string work_dir = "runs/pointmaze";  // stages go to <work_dir>/<region>/...
  uint64_t seed = 0;
  int threads = 1;
  std::string finetune = "all";  // "all" (the paper) or "inverse" (the authors' maze configs)
  bool progress = true;
  std::vector<std::string> methods = {"fist"};  // names from pointmaze_methods()
  // Seeds seed, seed+1, ...: each fine-tunes, trains the method's own models and evaluates anew;
  // the data, demos and pretrained models are shared (seed `seed`).
  int seeds = 1;
};

struct StageTiming {
  std::string stage;
  double seconds = 0;
  bool cached = false;
};

// Mean and population standard deviation of one statistic across seeds.
struct AcrossSeeds {
  double mean = 0, std = 0;
};

struct MethodResult {
  std::string method;
  std::vector<uint64_t> seeds;
  std::vector<EvaluationSummary> random_starts, demo_starts;  // per seed
  AcrossSeeds length_random, success_random, length_demo, success_demo;
  // Wall time of the run that produced these results: the method's own training, evaluation, and
  // any shared stage it was the first to need.
  double seconds = 0;
};

struct PointMazeRegionResult {
  std::string region;
  std::vector<MethodResult> methods;
  // The first method's first seed (FIST in the default run), for the main table.
  EvaluationSummary fist, fist_demo_starts;
  EvaluationSummary oracle, oracle_demo_starts;  // the waypoint oracle from the same starts
  std::vector<StageTiming> stages;
  double wall_seconds = 0;
  std::string directory;  // where result.json and <method>/seed<k>/ are
  std::string budget, finetune = "all";
  uint64_t seed = 0;
};

// Where a region's results go: <region_dir> when every parameter is fine-tuned (the paper), and
// <region_dir>/finetune-<mode> otherwise, so the two settings keep separate results beside the
// stages they share.
std::string pointmaze_results_dir(const std::string& region_dir, const std::string& finetune);

// Runs the methods of `options` on one region and writes <results dir>/result.json. Methods of an
// earlier run in the same directory (same budget, seed and fine-tuning) that this run does not
// redo are kept, so adding one method to a finished comparison runs only that method.
PointMazeRegionResult reproduce_pointmaze_region(const PointMazeReproductionOptions& options);

// Reads one result.json written by reproduce_pointmaze_region; methods in registry order, then
// names this build does not know. Throws fist::Error naming the file when it is not one.
PointMazeRegionResult read_pointmaze_result(const std::string& path);

// A markdown table of our numbers beside the paper's (Table 4), with the oracle's length for scale.
// With several methods, a second table lists every method (mean +- std across seeds).
std::string pointmaze_results_markdown(const std::vector<PointMazeRegionResult>& results, const PointMazeBudget& budget);

}  // namespace fist
