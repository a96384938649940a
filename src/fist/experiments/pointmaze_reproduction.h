#pragma once
// The paper's PointMaze experiment end to end (section 4, Table 4): offline data on a blocked
// layout, demos on the unblocked maze, skill and distance pretraining, fine-tuning on the demos,
// and evaluation of the FIST policy, each stage cached by its settings so a rerun skips what is done.
#include <cstdint>
#include <string>
#include <vector>

#include "fist/evaluation/maze_evaluation.h"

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
};

struct StageTiming {
  std::string stage;
  double seconds = 0;
  bool cached = false;
};

struct PointMazeRegionResult {
  std::string region;
  EvaluationSummary fist, oracle;                          // fixed random starts (the protocol)
  EvaluationSummary fist_demo_starts, oracle_demo_starts;  // starting from the demos' first states
  std::vector<StageTiming> stages;
  double wall_seconds = 0;
  std::string directory;
};

PointMazeRegionResult reproduce_pointmaze_region(const PointMazeReproductionOptions& options);

// A markdown table of our numbers beside the paper's (Table 4), with the oracle's length for scale.
std::string pointmaze_results_markdown(const std::vector<PointMazeRegionResult>& results, const PointMazeBudget& budget);

}  // namespace fist
