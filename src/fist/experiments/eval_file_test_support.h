#pragma once
// What a reproduction wrote, for tests that check it: the episodes of an evaluation's eval.json
// (against which its summary is checked) and a stage's recorded model config (include from
// *_test.cpp files only: it needs GoogleTest).
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/evaluation/metric.h"

namespace fist {

struct RecordedEpisode {
  int start = 0, run = 0, steps = 0;
  std::map<std::string, double> metrics;
};

inline std::vector<RecordedEpisode> recorded_episodes(const std::string& eval_json) {
  const auto j = nlohmann::json::parse(read_text_file(eval_json));
  std::vector<RecordedEpisode> out;
  for (const auto& e : j.at("episodes"))
    out.push_back({e.at("start").get<int>(), e.at("run").get<int>(), e.at("steps").get<int>(),
                   e.at("metrics").get<std::map<std::string, double>>()});
  return out;
}

// Expects every metric of `summary` to be the mean of the recorded episodes' values (every run has
// the same episodes, so the mean of the run means is the mean over episodes), and the solved starts
// (when counted) to be the starts that succeeded in every run.
inline void expect_summary_of_episodes(const EvaluationSummary& summary, const std::vector<MetricSpec>& metrics,
                                       const std::vector<RecordedEpisode>& episodes, const std::string& success = "") {
  ASSERT_EQ(summary.episodes, static_cast<int>(episodes.size()));
  ASSERT_EQ(summary.metrics.size(), metrics.size());
  for (size_t m = 0; m < metrics.size(); ++m) {
    double sum = 0;
    for (const auto& e : episodes) sum += e.metrics.at(metrics[m].name);
    EXPECT_NEAR(summary.metrics[m].mean, sum / static_cast<double>(episodes.size()), 1e-9) << metrics[m].name;
  }
  if (success.empty() || summary.solved_starts < 0) return;
  std::map<int, bool> solved;
  for (const auto& e : episodes) {
    const auto it = solved.find(e.start);
    const bool ok = e.metrics.at(success) == 1.0;
    solved[e.start] = it == solved.end() ? ok : it->second && ok;
  }
  int count = 0;
  for (const auto& [start, ok] : solved) count += ok ? 1 : 0;
  EXPECT_EQ(summary.solved_starts, count);
}

// The model config recorded in the config.json of the one stage directory "<kind>-<key>" under
// `variant_dir`.
inline nlohmann::json model_config_of_stage(const std::string& variant_dir, const std::string& kind) {
  std::vector<std::string> found;
  for (const auto& entry : std::filesystem::directory_iterator(variant_dir))
    if (entry.path().filename().string().rfind(kind + "-", 0) == 0) found.push_back(entry.path().string());
  EXPECT_EQ(found.size(), 1u) << kind << " stages under " << variant_dir;
  if (found.empty()) return nlohmann::json::object();
  return nlohmann::json::parse(read_text_file(found.front() + "/config.json")).at("model");
}

}  // namespace fist
