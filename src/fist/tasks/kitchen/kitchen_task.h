#pragma once
// The Kitchen as a task of the pipeline (paper section 4, Table 5; docs/design.md, Kitchen
// reproduction): the paper's four tasks, each with one sub-task its pretraining data never shows.
// The offline data is the scripted expert's 24 four-sub-task combinations, made once per budget
// for every task (shard by shard, resumable) and filtered per task; the demos are 10 expert
// episodes of the task's order; every episode starts from D4RL's reset (the offline data's near it
// with --data-start-noise; an evaluation protocol from perturbed starts) and is scored by the
// sub-tasks completed in the task's order, within 280 steps.
#include <memory>
#include <string>

#include "fist/experiments/task.h"

namespace fist {

struct KitchenTaskConfig {
  std::string name = "kitchen";  // the task's command word
  std::string model_folder;      // D4RL's kitchen model folder; empty: $FIST_KITCHEN_MODEL_DIR
  int demos = 10;                // demos per task
  // The smoke budget's data: the first `smoke_combinations` combinations, one episode each.
  int smoke_combinations = 4;
  int data_workers = 0;          // threads that generate the data; 0: one per core
};

std::unique_ptr<Task> make_kitchen_task(KitchenTaskConfig config = {});

// Episodes per combination of a budget's offline data (paper 25, as Relay Policy Learning's data;
// quick 10; smoke 1).
int kitchen_episodes_per_combination(const std::string& budget);

}  // namespace fist
