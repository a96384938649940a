#include "fist/experiments/results.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/fingerprint.h"
#include "fist/experiments/task.h"

namespace fist {

void fill_across_seeds(MethodResult& r) {
  r.across_seeds.clear();
  if (r.per_seed.empty()) return;
  const size_t P = r.per_seed.front().size();
  r.across_seeds.assign(P, {});
  for (size_t p = 0; p < P; ++p) {
    const size_t M = r.per_seed.front()[p].metrics.size();
    for (size_t m = 0; m < M; ++m) {
      AcrossSeeds a;
      for (const auto& s : r.per_seed) a.mean += s[p].metrics[m].mean;
      a.mean /= static_cast<double>(r.per_seed.size());
      for (const auto& s : r.per_seed) a.std += (s[p].metrics[m].mean - a.mean) * (s[p].metrics[m].mean - a.mean);
      a.std = std::sqrt(a.std / static_cast<double>(r.per_seed.size()));
      r.across_seeds[p].push_back(a);
    }
  }
}

const MethodResult* VariantResult::find(const std::string& method) const {
  for (const auto& m : methods)
    if (m.method == method) return &m;
  return nullptr;
}

namespace {

nlohmann::json summary_json(const EvaluationSummary& s, const std::vector<std::string>& metrics) {
  nlohmann::json j = {{"episodes", s.episodes}, {"starts", s.starts}, {"solved_starts", s.solved_starts}};
  for (size_t m = 0; m < metrics.size(); ++m)
    j[metrics[m]] = {{"mean", s.metrics.at(m).mean}, {"spread", s.metrics.at(m).spread}};
  return j;
}

EvaluationSummary summary_from(const nlohmann::json& j, const std::vector<std::string>& metrics) {
  EvaluationSummary s;
  s.episodes = j.at("episodes").get<int>();
  s.starts = j.value("starts", 0);
  s.solved_starts = j.value("solved_starts", -1);
  for (const auto& m : metrics) s.metrics.push_back({j.at(m).at("mean").get<double>(), j.at(m).at("spread").get<double>()});
  return s;
}

}  // namespace

std::vector<std::pair<std::string, std::vector<std::string>>> code_versions(const std::vector<VariantResult>& results) {
  std::vector<std::pair<std::string, std::vector<std::string>>> versions;
  for (const auto& r : results)
    for (const auto& m : r.methods) {
      const std::string v = m.code_version.empty() ? "unrecorded" : m.code_version;
      auto it = std::find_if(versions.begin(), versions.end(), [&](const auto& e) { return e.first == v; });
      if (it == versions.end()) it = versions.insert(versions.end(), {v, {}});
      it->second.push_back(r.variant + ": " + m.method);
    }
  return versions;
}

std::string result_json(const VariantResult& r) {
  nlohmann::json methods = nlohmann::json::object();
  for (const auto& m : r.methods) {
    nlohmann::json per_seed = nlohmann::json::array();
    for (size_t k = 0; k < m.seeds.size(); ++k) {
      nlohmann::json s = {{"seed", m.seeds[k]}};
      for (size_t p = 0; p < r.protocols.size(); ++p) s[r.protocols[p]] = summary_json(m.per_seed[k].at(p), r.metrics);
      per_seed.push_back(s);
    }
    nlohmann::json across = nlohmann::json::object();
    for (size_t p = 0; p < r.protocols.size(); ++p)
      for (size_t q = 0; q < r.metrics.size(); ++q)
        across[r.protocols[p]][r.metrics[q]] = {{"mean", m.across(p, q).mean}, {"std", m.across(p, q).std}};
    methods[m.method] = {{"description", m.description}, {"origin", m.origin},     {"code_version", m.code_version},
                         {"seconds", m.seconds},         {"seeds", per_seed}, {"across_seeds", across}};
  }
  nlohmann::json reference = nullptr;
  if (!r.reference_name.empty()) {
    reference = {{"name", r.reference_name}};
    for (size_t p = 0; p < r.protocols.size(); ++p) reference[r.protocols[p]] = summary_json(r.reference.at(p), r.metrics);
  }
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : r.stages) stages.push_back({{"stage", s.stage}, {"seconds", s.seconds}, {"cached", s.cached}});
  const nlohmann::json j = {{"task", r.task},           {"variant", r.variant},     {"budget", r.budget},
                            {"seed", r.seed},           {"finetune", r.finetune},   {"protocols", r.protocols},
                            {"metrics", r.metrics},     {"methods", methods},       {"reference", reference},
                            {"stages", stages},         {"wall_seconds", r.wall_seconds}};
  nlohmann::json out = j;
  // Only when held out, so that the development seeds' files stay as they were.
  if (r.seed_set != "dev") out["seed_set"] = r.seed_set;
  if (!r.budget_settings.empty()) out["budget_settings"] = nlohmann::json::parse(r.budget_settings);
  if (!r.inputs.empty()) out["inputs"] = nlohmann::json::parse(r.inputs);
  if (!r.code.empty()) out["code"] = nlohmann::json::parse(r.code);
  if (!r.experiment.empty()) out["experiment"] = nlohmann::json::parse(r.experiment);
  return out.dump(2) + "\n";
}

namespace {

// Every number under `j`, in key order (nlohmann's objects are sorted), each with its path.
void hash_numbers(const nlohmann::json& j, const std::string& path, uint64_t& hash) {
  if (j.is_object()) {
    for (const auto& [key, value] : j.items()) hash_numbers(value, path + "/" + key, hash);
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) hash_numbers(j[i], path + "/" + std::to_string(i), hash);
  } else if (j.is_number() || j.is_boolean() || j.is_null()) {
    // %.17g: the double's every bit; an integer as itself.
    char text[40];
    if (j.is_number_float()) std::snprintf(text, sizeof text, "%.17g", j.get<double>());
    const std::string item = path + "=" + (j.is_number_float() ? std::string(text) : j.dump()) + "\n";
    hash = fnv1a(item.data(), item.size(), hash);
  }
}

}  // namespace

std::string numbers_digest(const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("numbers_digest: not JSON: ") + e.what());
  }
  uint64_t hash = kFnv1aOffsetBasis;
  if (j.contains("methods"))
    for (const auto& [name, m] : j.at("methods").items())
      for (const char* part : {"seeds", "across_seeds"})
        if (m.contains(part)) hash_numbers(m.at(part), "methods/" + name + "/" + part, hash);
  if (j.contains("reference")) hash_numbers(j.at("reference"), "reference", hash);
  return hex64(hash);
}

VariantResult read_result(const Task& task, const std::vector<std::string>& order, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not a result.json of fist reproduce " + task.name() + ": " + e.what());
  }
  return read_result(task, order, j, path);
}

VariantResult read_result(const Task& task, const std::vector<std::string>& order, const nlohmann::json& j,
                          const std::string& path) {
  try {
    if (!j.contains("task") || !j.contains("protocols"))
      throw Error("it has no task or protocols (written by an older fist: rerun fist reproduce " + task.name() + ")");
    VariantResult r;
    r.task = j.at("task").get<std::string>();
    if (r.task != task.name()) throw Error("it holds results of task '" + r.task + "', not '" + task.name() + "'");
    r.variant = j.at("variant").get<std::string>();
    r.directory = std::filesystem::path(path).parent_path().string();
    r.budget = j.at("budget").get<std::string>();
    r.finetune = j.value("finetune", "all");
    if (j.contains("budget_settings")) r.budget_settings = j.at("budget_settings").dump();
    if (j.contains("inputs")) r.inputs = j.at("inputs").dump();
    if (j.contains("code")) r.code = j.at("code").dump();
    if (j.contains("experiment")) r.experiment = j.at("experiment").dump();
    r.seed = j.at("seed").get<uint64_t>();
    r.seed_set = j.value("seed_set", "dev");
    // The task's protocols and metrics, in its order; each must be in the file.
    const auto has = [](const nlohmann::json& list, const std::string& name) {
      return std::find(list.begin(), list.end(), name) != list.end();
    };
    for (const auto& p : task.protocols()) {
      if (!has(j.at("protocols"), p.name)) throw Error("it has no results for protocol '" + p.name + "'");
      r.protocols.push_back(p.name);
    }
    for (const auto& m : task.metrics()) {
      if (!has(j.at("metrics"), m.name)) throw Error("it has no metric '" + m.name + "'");
      r.metrics.push_back(m.name);
    }
    const auto& methods = j.at("methods");
    std::vector<std::string> names;
    for (const auto& n : order)
      if (methods.contains(n)) names.push_back(n);
    for (const auto& [n, _] : methods.items())
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    const std::vector<Method> known = task_method_list(task);
    for (const auto& name : names) {
      const auto& m = methods.at(name);
      MethodResult mr;
      mr.method = name;
      mr.description = m.value("description", "");
      mr.origin = m.value("origin", "");
      if (mr.origin.empty())  // a file older than the record: the origin this build gives the name
        for (const auto& k : known)
          if (k.name == name) mr.origin = origin_name(k.origin);
      if (!mr.origin.empty()) origin_named(mr.origin, "method '" + name + "'");  // checks it
      mr.code_version = m.value("code_version", "");
      mr.seconds = m.value("seconds", 0.0);
      for (const auto& s : m.at("seeds")) {
        mr.seeds.push_back(s.at("seed").get<uint64_t>());
        std::vector<EvaluationSummary> per_protocol;
        for (const auto& p : r.protocols) per_protocol.push_back(summary_from(s.at(p), r.metrics));
        mr.per_seed.push_back(per_protocol);
      }
      if (mr.seeds.empty()) throw Error("method '" + name + "' has no seed");
      fill_across_seeds(mr);
      r.methods.push_back(mr);
    }
    if (r.methods.empty()) throw Error("it lists no method");
    if (!j.at("reference").is_null()) {
      r.reference_name = j.at("reference").at("name").get<std::string>();
      for (const auto& p : r.protocols) r.reference.push_back(summary_from(j.at("reference").at(p), r.metrics));
    }
    for (const auto& s : j.at("stages"))
      r.stages.push_back({s.at("stage").get<std::string>(), s.at("seconds").get<double>(), s.at("cached").get<bool>()});
    r.wall_seconds = j.at("wall_seconds").get<double>();
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not a result.json of fist reproduce " + task.name() + ": " + e.what());
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
}

}  // namespace fist
