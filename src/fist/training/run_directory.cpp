#include "fist/training/run_directory.h"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"

namespace fist {
namespace fs = std::filesystem;

RunPaths::RunPaths(const std::string& out_dir)
    : dir(out_dir),
      config((fs::path(out_dir) / "config.json").string()),
      log((fs::path(out_dir) / "log.jsonl").string()),
      checkpoint((fs::path(out_dir) / "checkpoint.pt").string()),
      model((fs::path(out_dir) / "model.pt").string()),
      result((fs::path(out_dir) / "result.json").string()) {
  if (out_dir.empty()) throw Error("training needs an output directory");
}

namespace {

using Json = nlohmann::json;

void list_differences(const Json& a, const Json& b, const std::string& prefix, std::vector<std::string>& out) {
  if (a.is_object() && b.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      const auto other = b.find(it.key());
      if (other == b.end())
        out.push_back(prefix + it.key() + " (only in the existing run)");
      else
        list_differences(*it, *other, prefix + it.key() + ".", out);
    }
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key())) out.push_back(prefix + it.key() + " (only in this run)");
    return;
  }
  if (a != b) {
    std::string key = prefix.empty() ? "(top level)" : prefix.substr(0, prefix.size() - 1);
    out.push_back(key + ": " + a.dump() + " in the existing run, " + b.dump() + " now");
  }
}

Json comparable(Json j) {
  if (j.is_object()) {
    j.erase("threads");
    j.erase("progress");
    j.erase("code");  // which build started the run: a record, not a setting
    // The initial model is identified by its fingerprint; its path may be spelled differently.
    if (j.contains("inputs") && j["inputs"].is_object()) j["inputs"].erase("init_model");
  }
  return j;
}

}  // namespace

RunStart prepare_run_directory(const RunPaths& paths, const std::string& config_json) {
  const Json wanted = comparable(Json::parse(config_json));
  // What a run killed mid-write left (a checkpoint's or model's temporary) goes, so that it does
  // not keep a full disk full.
  if (fs::is_directory(paths.dir)) remove_stale_temporaries(paths.dir);
  if (fs::exists(paths.config)) {
    Json existing;
    try {
      existing = comparable(Json::parse(read_text_file(paths.config)));
    } catch (const nlohmann::json::exception& e) {
      throw Error(paths.config + ": unreadable (" + e.what() + "); delete '" + paths.dir + "' to start over");
    }
    if (existing != wanted) {
      std::vector<std::string> diffs;
      list_differences(existing, wanted, "", diffs);
      std::string listed;
      for (size_t i = 0; i < diffs.size() && i < 6; ++i) listed += (i ? "; " : "") + diffs[i];
      if (diffs.size() > 6) listed += "; ...";
      throw Error("output directory '" + paths.dir + "' holds a run with different settings (" + listed +
                  "); delete it or choose another output directory");
    }
    if (fs::exists(paths.model) && fs::exists(paths.result)) return RunStart::Cached;
    if (fs::exists(paths.checkpoint)) return RunStart::Resume;
    return RunStart::Fresh;
  }
  for (const auto* p : {&paths.checkpoint, &paths.model})
    if (fs::exists(*p))
      throw Error("output directory '" + paths.dir + "' holds " + fs::path(*p).filename().string() +
                  " but no config.json; delete it or choose another output directory");
  write_text_atomically(paths.config, config_json);
  return RunStart::Fresh;
}

JsonlLog::JsonlLog(const std::string& path, int64_t keep_through_step) : path_(path) {
  std::string kept;
  if (keep_through_step >= 0 && fs::exists(path)) {
    std::istringstream in(read_text_file(path));
    std::string line;
    while (std::getline(in, line)) {
      try {
        const Json j = Json::parse(line);
        if (j.contains("step") && j["step"].is_number() && j["step"].get<int64_t>() <= keep_through_step)
          kept += line + "\n";
      } catch (const nlohmann::json::exception&) {
        // a line cut short by a kill: dropped
      }
    }
  }
  write_text_atomically(path, kept);
  out_.open(path, std::ios::app | std::ios::binary);
  if (!out_) throw Error("cannot open '" + path + "' for appending");
}

void JsonlLog::write(const std::string& json_object) {
  out_ << json_object << '\n';
  out_.flush();
  if (!out_) throw Error("failed writing '" + path_ + "'");
}


namespace {

struct Hasher {
  uint64_t h = 0x243f6a8885a308d3ULL;
  void add(uint64_t x) {
    h ^= x + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
  }
  void add(const std::vector<double>& values) {
    add(values.size());
    for (double v : values) {
      uint64_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      add(bits);
    }
  }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

}  // namespace

std::string dataset_fingerprint(const Dataset& data) {
  Hasher h;
  h.add(static_cast<uint64_t>(data.observations.rows));
  h.add(static_cast<uint64_t>(data.observations.cols));
  h.add(static_cast<uint64_t>(data.actions.cols));
  h.add(data.observations.values);
  h.add(data.actions.values);
  for (size_t i = 0; i < data.terminals.size(); ++i)
    if (data.terminals[i] || (i < data.timeouts.size() && data.timeouts[i])) h.add(i * 4 + data.terminals[i]);
  return h.hex();
}

std::vector<std::pair<std::string, int64_t>> observation_key_pairs(const Dataset& data) {
  std::vector<std::pair<std::string, int64_t>> pairs;
  for (const auto& part : data.observation_keys) pairs.emplace_back(part.key, part.columns);
  return pairs;
}

TrainingResult cached_training_result(const RunPaths& paths) {
  auto result = training_result_from_json(read_text_file(paths.result), paths.result);
  result.from_cache = true;
  result.model_path = paths.model;
  return result;
}

}  // namespace fist
