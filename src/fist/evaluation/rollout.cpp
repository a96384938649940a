#include "fist/evaluation/rollout.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <exception>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/common/rng.h"
#include "fist/evaluation/policy_fit.h"

namespace fist {

EvaluationSummary summarize(const std::vector<EpisodeRecord>& episodes, int runs, const std::vector<MetricSpec>& metrics) {
  EvaluationSummary s;
  s.episodes = static_cast<int>(episodes.size());
  s.metrics.resize(metrics.size());
  if (episodes.empty() || runs <= 0) return s;
  const size_t R = static_cast<size_t>(runs);
  std::vector<int> run_count(R, 0);
  for (const auto& e : episodes) run_count[static_cast<size_t>(e.run)]++;
  for (size_t m = 0; m < metrics.size(); ++m) {
    std::vector<double> run_mean(R, 0.0);
    for (const auto& e : episodes) run_mean[static_cast<size_t>(e.run)] += e.metrics.at(m);
    for (size_t r = 0; r < R; ++r) run_mean[r] /= std::max(1, run_count[r]);
    double mean = 0;
    for (double x : run_mean) mean += x;
    mean /= static_cast<double>(R);
    double sum_sq = 0;
    for (double x : run_mean) sum_sq += (x - mean) * (x - mean);
    MetricValue& v = s.metrics[m];
    v.mean = mean;
    if (metrics[m].spread == MetricSpread::StandardError)
      v.spread = runs > 1 ? std::sqrt(sum_sq / (runs - 1)) / std::sqrt(runs) : 0.0;
    else
      v.spread = std::sqrt(sum_sq / runs);
  }
  return s;
}

Rollouts run_rollouts(const EnvironmentFactory& make_env, const ScorerFactory& make_scorer,
                      const std::vector<MetricSpec>& metrics, BatchPolicy& policy,
                      const std::vector<std::vector<double>>& starts, const RolloutConfig& config,
                      Progress* progress) {
  if (starts.empty() || config.runs < 1 || config.max_steps < 1)
    throw Error("evaluation: start states, runs and max steps must all be positive");
  const auto clock_start = std::chrono::steady_clock::now();
  Rollouts result;
  result.config = config;
  result.starts = starts;
  const int total = static_cast<int>(starts.size()) * config.runs;
  result.episodes.resize(static_cast<size_t>(total));

  // Each slot runs one episode at a time and takes the next one from the queue when it ends.
  const int64_t slots = std::min<int64_t>(policy.max_batch(), total);
  if (slots < 1) throw Error("evaluation: the policy serves no episode (max_batch 0)");
  std::vector<std::unique_ptr<Environment>> envs;
  std::vector<std::unique_ptr<EpisodeScorer>> scorers;
  for (int64_t b = 0; b < slots; ++b) {
    envs.push_back(make_env());
    scorers.push_back(make_scorer());
  }
  const int S = envs.front()->observation_size(), A = envs.front()->action_size();
  for (const auto& s : starts)
    if (static_cast<int>(s.size()) != envs.front()->start_size())
      throw Error("evaluation: a start state has " + std::to_string(s.size()) + " values, the environment takes " +
                  std::to_string(envs.front()->start_size()));
  check_sizes_fit("evaluation: the policy", policy.observation_size(), policy.action_size(), *envs.front(),
                  "the environment");
  result.observation_size = S;
  result.action_size = A;
  const size_t M = metrics.size();
  std::vector<int> episode_of(static_cast<size_t>(slots), -1), steps(static_cast<size_t>(slots), 0);
  std::vector<double> obs(static_cast<size_t>(slots * S)), actions(static_cast<size_t>(slots * A));
  int next_episode = 0, finished = 0;

  auto record = [&](EpisodeRecord& out, const double* o) {
    if (config.record_observations) out.observations.insert(out.observations.end(), o, o + S);
  };
  auto start_episode = [&](int64_t b) {
    const size_t sb = static_cast<size_t>(b);
    if (next_episode >= total) {
      episode_of[sb] = -1;
      return;
    }
    const int e = next_episode++;
    EpisodeRecord& out = result.episodes[static_cast<size_t>(e)];
    out.start = e / config.runs;
    out.run = e % config.runs;
    Environment& env = *envs[sb];
    env.seed_episode(derive_seed(config.seed ^ 0x656e76ull, static_cast<uint64_t>(e)));  // "env"
    env.reset_to(starts[static_cast<size_t>(out.start)].data());
    double* o = &obs[sb * static_cast<size_t>(S)];
    env.observation(o);
    scorers[sb]->begin(env, o);
    policy.reset(b, derive_seed(config.seed, static_cast<uint64_t>(e)));
    episode_of[sb] = e;
    steps[sb] = 0;
    record(out, o);
  };
  for (int64_t b = 0; b < slots; ++b) start_episode(b);

  // Steps slots [b0, b1): each slot's environment, scorer and episode record are its own, so
  // ranges run on threads of their own without sharing anything.
  std::vector<char> ended(static_cast<size_t>(slots), 0);
  std::mutex failure_mutex;
  std::exception_ptr failure;
  const auto step_slots = [&](int64_t b0, int64_t b1) noexcept {
    try {
    for (int64_t b = b0; b < b1; ++b) {
      const size_t sb = static_cast<size_t>(b);
      const int e = episode_of[sb];
      if (e < 0) continue;
      Environment& env = *envs[sb];
      const double* a = &actions[sb * static_cast<size_t>(A)];
      if (config.record_observations) {
        auto& recorded = result.episodes[static_cast<size_t>(e)].actions;
        recorded.insert(recorded.end(), a, a + A);
      }
      env.step(a);
      int& t = steps[sb];
      ++t;
      double* o = &obs[sb * static_cast<size_t>(S)];
      env.observation(o);
      record(result.episodes[static_cast<size_t>(e)], o);
      const bool done = scorers[sb]->after_step(env, o, t);
      result.episodes[static_cast<size_t>(e)].task_done = done;
      ended[sb] = done || t >= config.max_steps;
    }
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
    }
  };
  const int64_t env_threads = std::max<int64_t>(1, config.env_threads);
  std::vector<std::thread> helpers;
  while (finished < total) {
    int64_t active = 0;  // slots 0..active-1 are stepped
    for (int64_t b = 0; b < slots; ++b)
      if (episode_of[static_cast<size_t>(b)] >= 0) active = b + 1;
    policy.act_batch(active, obs.data(), actions.data());
    const int64_t parts = std::min(env_threads, active);
    if (parts <= 1) {
      step_slots(0, active);
    } else {
      helpers.clear();
      for (int64_t k = 1; k < parts; ++k) helpers.emplace_back(step_slots, active * k / parts, active * (k + 1) / parts);
      step_slots(0, active / parts);
      for (auto& h : helpers) h.join();
    }
    if (failure) std::rethrow_exception(failure);
    for (int64_t b = 0; b < active; ++b) {
      const size_t sb = static_cast<size_t>(b);
      const int e = episode_of[sb];
      if (e < 0) continue;
      ++result.env_steps;
      const int t = steps[sb];
      EpisodeRecord& out = result.episodes[static_cast<size_t>(e)];
      if (ended[sb]) {
        out.steps = t;
        const double* o = &obs[sb * static_cast<size_t>(S)];
        out.final_observation.assign(o, o + S);
        out.metrics.assign(M, 0.0);
        scorers[sb]->finish(t, config.max_steps, out.metrics.data());
        ++finished;
        if (progress) progress->tick(finished);
        start_episode(b);
      }
    }
  }
  result.summary = summarize(result.episodes, config.runs, metrics);
  result.summary.starts = static_cast<int>(starts.size());
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  return result;
}

std::vector<std::vector<double>> per_start_means(const Rollouts& rollouts, size_t metric_count) {
  std::vector<std::vector<double>> means(rollouts.starts.size(), std::vector<double>(metric_count, 0.0));
  std::vector<int> count(rollouts.starts.size(), 0);
  for (const auto& e : rollouts.episodes) {
    const size_t s = static_cast<size_t>(e.start);
    for (size_t m = 0; m < metric_count; ++m) means.at(s)[m] += e.metrics.at(m);
    ++count[s];
  }
  for (size_t s = 0; s < means.size(); ++s)
    for (double& v : means[s]) v /= std::max(1, count[s]);
  return means;
}

int solved_starts(const Rollouts& rollouts, size_t metric_count, size_t success_metric) {
  int solved = 0;
  for (const auto& m : per_start_means(rollouts, metric_count)) solved += m.at(success_metric) >= 1.0 ? 1 : 0;
  return solved;
}

void write_per_start_csv(const Rollouts& rollouts, const std::vector<MetricSpec>& metrics, const std::string& path) {
  std::ostringstream csv;
  csv << "start";
  const size_t S = rollouts.starts.empty() ? 0 : rollouts.starts.front().size();
  for (size_t k = 0; k < S; ++k) csv << ",state" << k;
  csv << ",runs";
  for (const auto& m : metrics) csv << ',' << m.name;
  csv << '\n';
  const auto means = per_start_means(rollouts, metrics.size());
  for (size_t s = 0; s < rollouts.starts.size(); ++s) {
    csv << s;
    for (double v : rollouts.starts[s]) csv << ',' << v;
    csv << ',' << rollouts.config.runs;
    for (double v : means[s]) csv << ',' << v;
    csv << '\n';
  }
  write_text_atomically(path, csv.str());
}

Dataset rollouts_dataset(const Rollouts& rollouts) {
  const int64_t S = rollouts.observation_size, A = rollouts.action_size;
  int64_t rows = 0;
  for (const auto& e : rollouts.episodes) {
    if (static_cast<int64_t>(e.actions.size()) != e.steps * A ||
        static_cast<int64_t>(e.observations.size()) != (e.steps + 1) * S)
      throw Error("rollouts: episodes were not recorded (RolloutConfig::record_observations)");
    rows += e.steps;
  }
  Dataset d;
  d.precision = Precision::Float64;
  d.observations = Array2D(rows, S);
  d.actions = Array2D(rows, A);
  d.rewards.assign(static_cast<size_t>(rows), 0.0);
  d.terminals.assign(static_cast<size_t>(rows), 0);
  d.timeouts.assign(static_cast<size_t>(rows), 0);
  Array2D& start = d.infos["start"] = Array2D(rows, 1);
  Array2D& run = d.infos["run"] = Array2D(rows, 1);
  int64_t r = 0;
  for (const auto& e : rollouts.episodes) {
    for (int64_t t = 0; t < e.steps; ++t, ++r) {
      std::copy_n(e.observations.begin() + t * S, S, d.observations.row(r));
      std::copy_n(e.actions.begin() + t * A, A, d.actions.row(r));
      start.at(r, 0) = e.start;
      run.at(r, 0) = e.run;
    }
    if (e.steps > 0) {
      (e.task_done ? d.terminals : d.timeouts)[static_cast<size_t>(r - 1)] = 1;
      add_final_observation(d, e.observations.data() + e.steps * S);
    }
  }
  return d;
}

void write_rollouts(const Rollouts& ev, const std::vector<MetricSpec>& metrics, const std::string& json_path,
                    const std::string& csv_path) {
  nlohmann::json episodes = nlohmann::json::array();
  std::ostringstream csv;
  csv << "start,run,steps";
  for (const auto& m : metrics) csv << ',' << m.name;
  csv << '\n';
  for (const auto& e : ev.episodes) {
    nlohmann::json values = nlohmann::json::object();
    csv << e.start << ',' << e.run << ',' << e.steps;
    for (size_t m = 0; m < metrics.size(); ++m) {
      values[metrics[m].name] = e.metrics.at(m);
      csv << ',' << e.metrics.at(m);
    }
    csv << '\n';
    episodes.push_back(
        {{"start", e.start}, {"run", e.run}, {"steps", e.steps}, {"metrics", values}, {"final_observation", e.final_observation}});
  }
  nlohmann::json summary = nlohmann::json::object();
  for (size_t m = 0; m < metrics.size(); ++m)
    summary[metrics[m].name] = {{"mean", ev.summary.metrics.at(m).mean}, {"spread", ev.summary.metrics.at(m).spread}};
  const auto& c = ev.config;
  const nlohmann::json j = {
      {"config", {{"starts", ev.starts.size()}, {"runs", c.runs}, {"max_steps", c.max_steps}, {"seed", c.seed}}},
      {"episodes_total", ev.summary.episodes},
      {"summary", summary},
      {"env_steps", ev.env_steps},
      {"wall_seconds", ev.wall_seconds},
      {"env_steps_per_second", ev.wall_seconds > 0 ? ev.env_steps / ev.wall_seconds : 0.0},
      {"start_states", ev.starts},
      {"episodes", episodes},
  };
  if (!json_path.empty()) write_text_atomically(json_path, j.dump(2) + "\n");
  if (!csv_path.empty()) write_text_atomically(csv_path, csv.str());
}

}  // namespace fist
