#pragma once
// The paper's experiment for any task, end to end: offline data and demos from the task's
// generators, skill and distance pretraining, fine-tuning on the demos, then every method and seed
// evaluated under every protocol of the task, beside the task's reference policy. Each stage is
// cached by its settings, so a rerun skips what is done.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fist/experiments/results.h"
#include "fist/experiments/task.h"

namespace fist {

struct ReproductionOptions {
  std::string variant;             // one of task.variants()
  Budget budget;
  std::string work_dir = "runs";   // stages go to <work_dir>/<variant>/...
  uint64_t seed = 0;
  int threads = 1;
  std::string finetune = "all";    // "all" (the paper) or "inverse" (only the priors)
  // Fine-tuning epochs in place of the budget's, with results in their own directory
  // (results_dir); 0: the budget's.
  int finetune_epochs = 0;
  bool progress = true;
  std::vector<std::string> methods = {"fist"};
  // Seeds seed, seed+1, ... of the seed set: each fine-tunes, trains the method's own models and
  // evaluates anew; the data, demos and pretrained models are shared (seed `seed`).
  int seeds = 1;
  std::string seed_set = "dev";  // "dev" or "heldout" (first_seed_of)
  // A user's demo file (D4RL layout, checked by Task::check_demos) instead of the task's
  // generated demos; empty: generate them.
  std::string demos_file;
  // Processes that run the seeds at once (seed k of the list goes to process k mod jobs; 1: this
  // process alone). Results are those of one process to the bit: each seed trains and evaluates
  // alone on its own seed, and a shared stage is trained once, the others waiting for it. Process
  // k > 0 runs worker_command(the experiment's file, its seeds, a result file), which must run the
  // experiment in that file (<results dir>/experiment.<pid>.json, experiments/experiment_spec.h)
  // with worker_seeds and worker_result set (`fist reproduce --experiment FILE --worker-seeds ...
  // --worker-result ...`), its output going to <results dir>/worker<k>.<pid>.log.
  int jobs = 1;
  std::function<std::vector<std::string>(const std::string& experiment_file, const std::vector<uint64_t>& seeds,
                                         const std::string& result_file)>
      worker_command;
  // A worker: runs only these seeds (no reference policy) and writes its results to worker_result
  // for the process that started it, instead of result.json.
  std::vector<uint64_t> worker_seeds;
  std::string worker_result;
};

// The seed sets of the per-seed stages (fine-tuning, method training, evaluation starts), over the
// same data, demos and pretraining (base seed `seed`): "dev", seeds seed, seed+1, ..., those this
// project's methods and settings were chosen on; "heldout", seeds seed+100, seed+101, ..., never
// used to choose anything, for the headline numbers. Held-out results go to <results dir>/heldout.
inline constexpr uint64_t kHeldoutSeedOffset = 100;
// The first seed of `seed_set` over base seed `seed`; throws fist::Error naming it when it is
// neither "dev" nor "heldout".
uint64_t first_seed_of(const std::string& seed_set, uint64_t seed);

// Seeds as `--worker-seeds` reads them: "0,1,2".
std::string seed_list(const std::vector<uint64_t>& seeds);

// Where a variant's results go: <variant_dir> when every parameter is fine-tuned (the paper) for
// the budget's epochs, <variant_dir>/finetune-<mode> for another mode, then /finetune-epochs-<N>
// for other epochs (finetune_epochs > 0), then /heldout for the held-out seeds, so each setting
// keeps its results beside the stages they share.
std::string results_dir(const std::string& variant_dir, const std::string& finetune, int finetune_epochs = 0,
                        const std::string& seed_set = "dev");
// `budget` with its fine-tuning epochs replaced by `finetune_epochs` when that is set (> 0).
Budget with_finetune_epochs(Budget budget, int finetune_epochs);
// The `fist reproduce` options that pick those results (" --finetune inverse --finetune-epochs 50";
// "" for the paper's way).
std::string results_options(const std::string& finetune, int finetune_epochs = 0, const std::string& seed_set = "dev");

// Runs the methods of `options` on one variant and writes <results dir>/result.json. Methods of an
// earlier run in the same directory (same budget, seed and fine-tuning) that this run does not
// redo are kept, so adding one method to a finished comparison runs only that method.
VariantResult reproduce_variant(const Task& task, const ReproductionOptions& options);

// A markdown table of the first method's numbers beside the paper's, with the reference policy's
// for scale; with several methods or seeds, a second table lists every method (mean +- std
// across seeds).
std::string results_markdown(const Task& task, const std::vector<VariantResult>& results, const Budget& budget);

}  // namespace fist
