#pragma once
// The results of `fist reproduce <task>` for one variant: per method, per seed, per protocol, per
// metric (any number of each, named by the task), written to and read from <results dir>/result.json.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fist/evaluation/metric.h"

namespace fist {

class Task;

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
  std::string method, description;
  std::string origin;        // origin_name of the method (experiments/method.h)
  // BuildInfo::version of the fist that produced these numbers ("" in files older than it): an
  // earlier run's methods kept beside this run's may be of other code.
  std::string code_version;
  std::vector<uint64_t> seeds;
  std::vector<std::vector<EvaluationSummary>> per_seed;  // [seed][protocol]
  std::vector<std::vector<AcrossSeeds>> across_seeds;    // [protocol][metric], of the metric's mean
  // Time of the run that produced these results: each seed's training and evaluation (and any
  // shared stage it was the first to need), added up; with seeds in parallel processes
  // (`--jobs`), more than the wall time.
  double seconds = 0;

  const AcrossSeeds& across(size_t protocol, size_t metric) const { return across_seeds.at(protocol).at(metric); }
};

// across_seeds from per_seed.
void fill_across_seeds(MethodResult& result);

struct VariantResult {
  std::string task, variant;
  std::vector<std::string> protocols, metrics;  // names, in the task's order
  std::vector<MethodResult> methods;
  std::string reference_name;                   // "" when the task has no reference policy
  std::vector<EvaluationSummary> reference;     // [protocol], from the same starts
  std::vector<StageTiming> stages;
  double wall_seconds = 0;
  std::string directory;  // where result.json and <method>/seed<k>/ are
  std::string budget, finetune = "all";
  std::string budget_settings;  // budget_settings_json of the run's budget ("" in files older than it)
  // What the methods trained and were evaluated on, as a JSON object: the data's and the demos'
  // settings ("" in files older than it). Results of other data or demos are not merged.
  std::string inputs;
  uint64_t seed = 0;
  std::string seed_set = "dev";  // the per-seed stages' seed set (reproduction.h, first_seed_of)
  // build_info_json of the fist that last wrote the file, as a JSON object ("" in older files).
  std::string code;
  // The experiment that last wrote it (experiments/experiment_spec.h), as a JSON object ("" in older files).
  std::string experiment;

  const MethodResult* find(const std::string& method) const;
};

// The code versions of `results`' methods, each with the "<variant>: <method>" list it produced
// ("unrecorded" for files older than the record), in the order met.
std::vector<std::pair<std::string, std::vector<std::string>>> code_versions(const std::vector<VariantResult>& results);

// The JSON text of result.json, and its reading: protocols and metrics are matched by name to the
// task's, methods put in `method_order` (then names this build does not know). Throws fist::Error
// naming the file and the missing key when `path` is not one.
std::string result_json(const VariantResult& result);
VariantResult read_result(const Task& task, const std::vector<std::string>& method_order, const std::string& path);
// The same from the file's parsed contents (`path` names it in errors and gives the directory).
VariantResult read_result(const Task& task, const std::vector<std::string>& method_order, const nlohmann::json& contents,
                          const std::string& path);

// The digest of result.json's numbers (16 hex digits): every number of its methods' results and of
// the reference's, with where each sits, and nothing that differs between two runs of the same
// numbers (times, code versions, paths, descriptions). Two runs that print the same digest made the
// same numbers to the bit; `fist reproduce` prints it at the end. Throws fist::Error on text that
// is not JSON.
std::string numbers_digest(const std::string& result_json_text);

}  // namespace fist
