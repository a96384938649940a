#include "fist/tasks/kitchen/kitchen_scorer.h"

namespace fist {

std::vector<MetricSpec> kitchen_metrics(int subtasks) {
  MetricSpec s;
  s.name = "subtasks";
  s.label = "sub-tasks";
  s.higher_is_better = true;
  s.spread = MetricSpread::StandardError;
  s.decimals = 2;
  s.normalise_from = 0;
  s.normalise_to = subtasks;
  return {s};
}

}  // namespace fist
