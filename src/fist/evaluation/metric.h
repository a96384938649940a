#pragma once
// What a task measures of an episode, and how an evaluation summarises it across runs. Every
// result and report is written in terms of these specs, so a task with other metrics needs no
// change to the result or report code.
#include <string>
#include <vector>

namespace fist {

// How a protocol's summary spreads a metric across its runs (a run = one episode from every start).
enum class MetricSpread {
  StandardError,  // sample std of the runs' means / sqrt(runs) (the paper's episode length)
  Deviation,      // population std of the runs' means (the paper's success rate)
};

struct MetricSpec {
  std::string name;         // "length", "success", "subtasks": a key in every result file
  std::string label;        // for tables: "length", "success"
  bool higher_is_better = true;
  MetricSpread spread = MetricSpread::Deviation;
  int decimals = 2;         // how tables print it
  // The paper's normalised score, (value - normalise_from) / (normalise_to - normalise_from):
  // PointMaze length (2000 - length) / 2000 has from 2000, to 0; the Kitchen's sub-tasks from 0, to 4.
  double normalise_from = 0, normalise_to = 1;
  double normalised(double value) const { return (value - normalise_from) / (normalise_to - normalise_from); }
};

// One metric of an evaluation: the mean over runs of each run's mean, and its spread.
struct MetricValue {
  double mean = 0, spread = 0;
};

// A protocol's summary: one value per metric, in the task's metric order.
struct EvaluationSummary {
  int episodes = 0;
  std::vector<MetricValue> metrics;
  // Start states evaluated, and how many of them succeeded in every run (-1: the task names no
  // success metric).
  int starts = 0, solved_starts = -1;
};

// The index of `name` in `specs`; throws fist::Error naming it and the known ones when absent.
size_t metric_index(const std::vector<MetricSpec>& specs, const std::string& name);

}  // namespace fist
