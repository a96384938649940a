#pragma once
// The generic evaluation: episodes from given start states, each start run several times, with
// the policy batched across episodes; every episode ends when the task's scorer says so or at the
// cap. Any task's environment and scorer plug in; the protocol (which starts) is the task's.
#include <cstdint>
#include <string>
#include <vector>

#include "fist/runtime/batch_policy.h"
#include "fist/data/dataset.h"
#include "fist/evaluation/episode_scorer.h"
#include "fist/evaluation/metric.h"

namespace fist {

class Progress;

struct RolloutConfig {
  int runs = 10;              // runs of every start
  int max_steps = 2000;       // episode cap
  uint64_t seed = 0;          // the policy's per-episode seeds derive from it
  bool record_observations = true;  // the observations and the actions taken
  // Threads that step the environments of the batch's episodes between two policy steps (the
  // policy acts for the whole batch on the calling thread). More than 1 pays where a step is
  // costly (the Kitchen's is about 10 ms); results do not depend on it.
  int env_threads = 1;
};

struct EpisodeRecord {
  int start = 0, run = 0;
  int steps = 0;                      // steps taken
  std::vector<double> metrics;        // the scorer's, in the task's metric order
  std::vector<double> observations;   // (steps + 1) x observation size, when recorded
  std::vector<double> actions;        // steps x action size, when recorded
  std::vector<double> final_observation;  // where the episode ended (always recorded)
  bool task_done = false;             // the scorer ended it (not the cap)
};

struct Rollouts {
  RolloutConfig config;
  int observation_size = 0, action_size = 0;
  std::vector<std::vector<double>> starts;
  std::vector<EpisodeRecord> episodes;  // start-major: start s, run r at s * runs + r
  EvaluationSummary summary;
  int64_t env_steps = 0;
  double wall_seconds = 0;
};

Rollouts run_rollouts(const EnvironmentFactory& make_env, const ScorerFactory& make_scorer,
                      const std::vector<MetricSpec>& metrics, BatchPolicy& policy,
                      const std::vector<std::vector<double>>& starts, const RolloutConfig& config,
                      Progress* progress = nullptr);

// Per metric: each run's mean over its episodes, then their mean and spread (MetricSpread).
EvaluationSummary summarize(const std::vector<EpisodeRecord>& episodes, int runs, const std::vector<MetricSpec>& metrics);

// Each start's metrics, averaged over its runs: [start][metric].
std::vector<std::vector<double>> per_start_means(const Rollouts& rollouts, size_t metric_count);
// How many starts succeeded in every run: those whose mean of the metric at `success_metric`
// (1 for a success, 0 for a failure) is 1.
int solved_starts(const Rollouts& rollouts, size_t metric_count, size_t success_metric);
// One row per start: its index, state and each metric's mean over its runs.
void write_per_start_csv(const Rollouts& rollouts, const std::vector<MetricSpec>& metrics, const std::string& path);

// The recorded episodes as a D4RL-layout dataset (float64): row t of an episode holds its
// observation and action t (the final observation, which no action follows, is left out); the
// last row is terminal where the task ended the episode and a timeout where the cap did. Rewards
// are 0 (the episode's metrics are in write_rollouts' files); infos/start and infos/run name each
// row's episode. Throws fist::Error when the rollouts were run without recording.
Dataset rollouts_dataset(const Rollouts& rollouts);

// The configuration, summary, start states and per-episode metrics as JSON, and one CSV row per
// episode; an empty path skips that file.
void write_rollouts(const Rollouts& rollouts, const std::vector<MetricSpec>& metrics, const std::string& json_path,
                    const std::string& csv_path);

}  // namespace fist
