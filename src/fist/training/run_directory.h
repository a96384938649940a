#pragma once
// A training run's directory, the contract every trainer keeps: config.json (the resolved config
// and what identifies its inputs), log.jsonl, checkpoint.pt, model.pt and result.json; how a run
// there starts (fresh, resumed or cached), and the fingerprints that tell its inputs apart.
#include <cstdint>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "fist/common/fingerprint.h"
#include "fist/data/dataset.h"
#include "fist/training/training_config.h"

namespace fist {

// ---- the run directory ----

struct RunPaths {
  explicit RunPaths(const std::string& out_dir);
  std::string dir, config, log, checkpoint, model, result;
};

enum class RunStart { Fresh, Resume, Cached };

// Decides how a run in `paths.dir` starts, given its resolved config.json text:
//   config.json absent: Fresh (the directory is created and config.json written; a stray
//     checkpoint.pt or model.pt without a config.json is an error);
//   config.json equal (ignoring "threads" and "progress", which do not change the result, "code",
//     the build that started the run, and the spelling of inputs.init_model, whose fingerprint is
//     compared):
//     Cached when model.pt and result.json exist, Resume when checkpoint.pt exists, Fresh otherwise;
//   config.json different: fist::Error naming the directory and the first differing keys.
RunStart prepare_run_directory(const RunPaths& paths, const std::string& config_json);
// The result of the finished run in `paths`, marked as coming from the cache.
TrainingResult cached_training_result(const RunPaths& paths);

// log.jsonl: one JSON object a line, flushed as written. On open, lines of an earlier session
// with "step" > keep_through_step are dropped (resume from step k keeps the log up to k; a fresh
// start passes -1 and begins an empty log).
class JsonlLog {
 public:
  JsonlLog(const std::string& path, int64_t keep_through_step);
  void write(const std::string& json_object);

 private:
  std::ofstream out_;
  std::string path_;
};

// ---- what identifies the inputs (file_fingerprint: common/fingerprint.h) ----

// A 64-bit hash (hex) of a dataset's observations, actions and episode flags, recorded in
// config.json so a rerun on other data in the same directory is not mistaken for a cached run.
std::string dataset_fingerprint(const Dataset& data);
// The keys a dictionary observation was flattened from, as [key, columns] pairs (config.json's
// inputs.observation_keys); empty for a flat observation.
std::vector<std::pair<std::string, int64_t>> observation_key_pairs(const Dataset& data);

}  // namespace fist
