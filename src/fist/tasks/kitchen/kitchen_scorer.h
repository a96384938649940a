#pragma once
// The Kitchen's episode scorer (docs/design.md, Kitchen (planned)): the authors' reward, sub-tasks
// completed in the task's order (InOrderSubtasks) on the observed qpos; the episode is done when
// all of them have counted.
#include <vector>

#include "fist/evaluation/episode_scorer.h"
#include "fist/evaluation/metric.h"
#include "fist/tasks/kitchen/kitchen_subtasks.h"

namespace fist {

// One metric, "subtasks": sub-tasks completed in order; mean +- standard error over the runs,
// normalised by the task's number of sub-tasks (4 in the paper).
std::vector<MetricSpec> kitchen_metrics(int subtasks = 4);

class KitchenScorer final : public EpisodeScorer {
 public:
  explicit KitchenScorer(std::vector<KitchenSubtask> task) : reward_(std::move(task)) {}
  void begin(const Environment&, const double*) override { reward_.reset(); }
  // The observation's first 30 values are the observed qpos, which the completion test reads.
  bool after_step(const Environment&, const double* observation, int) override {
    reward_.update(observation);
    return reward_.done();
  }
  void finish(int, int, double* metrics) const override { metrics[0] = reward_.count(); }
  const InOrderSubtasks& reward() const { return reward_; }

 private:
  InOrderSubtasks reward_;
};

}  // namespace fist
