#include "fist/experiments/results.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>

namespace fist {
namespace {

// A result.json as fist reproduce writes it: two methods, three seeds, two protocols, a reference.
std::string a_result_json() {
  VariantResult r;
  r.task = "pointmaze";
  r.variant = "left";
  r.protocols = {"random", "replay"};
  r.metrics = {"length", "success"};
  r.budget = "quick";
  for (const std::string name : {"fist", "bc"}) {
    MethodResult m;
    m.method = name;
    m.description = name + " described";
    m.code_version = "0.1.0+abc";
    m.seconds = 12.5;
    for (int k = 0; k < 3; ++k) {
      m.seeds.push_back(static_cast<uint64_t>(k));
      EvaluationSummary s;
      s.episodes = 100 + k;
      s.starts = 20;
      s.solved_starts = 10 + k;
      s.metrics = {{300.0 + k / 3.0, 1.5}, {0.9 - k * 0.01, 0.1}};
      m.per_seed.push_back({s, s});
    }
    fill_across_seeds(m);
    r.methods.push_back(m);
  }
  r.reference_name = "waypoint oracle";
  EvaluationSummary ref;
  ref.episodes = 300;
  ref.metrics = {{250.0, 3.0}, {1.0, 0.0}};
  r.reference = {ref, ref};
  r.stages.push_back({"skill pretraining", 100.0, false});
  r.wall_seconds = 1234.5;
  return result_json(r);
}

// Every number's path in `j`, with a function that changes it in place.
void each_number(nlohmann::json& j, const std::string& path,
                 const std::function<void(const std::string&, nlohmann::json&)>& visit) {
  if (j.is_object()) {
    for (auto& [key, value] : j.items()) each_number(value, path + "/" + key, visit);
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) each_number(j[i], path + "/" + std::to_string(i), visit);
  } else if (j.is_number()) {
    visit(path, j);
  }
}

// What a rerun of the same numbers may change (times), and the settings recorded beside the
// results (the base seed, the budget, the experiment): the rest, every number of the methods' and
// the reference's results, is what the digest covers.
bool is_record_not_result(const std::string& path) {
  if (path.find("seconds") != std::string::npos) return true;
  return path.rfind("/methods/", 0) != 0 && path.rfind("/reference/", 0) != 0;
}

TEST(NumbersDigest, ChangesWhenAnyResultNumberChangesAndNotWithTimesOrSettings) {
  const std::string text = a_result_json();
  const std::string digest = numbers_digest(text);
  EXPECT_EQ(digest.size(), 16u);
  EXPECT_EQ(numbers_digest(text), digest);
  nlohmann::json j = nlohmann::json::parse(text);
  int results = 0, records = 0;
  each_number(j, "", [&](const std::string& path, nlohmann::json& value) {
    const nlohmann::json kept = value;
    // The least change a number can take: its last bit, or one for an integer.
    value = kept.is_number_float() ? nlohmann::json(std::nextafter(kept.get<double>(), 1e300))
                                   : nlohmann::json(kept.get<int64_t>() + 1);
    const std::string changed = numbers_digest(j.dump());
    value = kept;
    if (is_record_not_result(path)) {
      EXPECT_EQ(changed, digest) << path << " is a time, not a result";
      ++records;
    } else {
      EXPECT_NE(changed, digest) << path << " is a result the digest misses";
      ++results;
    }
  });
  EXPECT_GT(results, 50);
  EXPECT_GE(records, 5);  // two methods' seconds, a stage's seconds, the wall time, the base seed
  // Nor with the words and versions around the numbers.
  j["methods"]["fist"]["code_version"] = "0.2.0";
  j["methods"]["fist"]["description"] = "other words";
  EXPECT_EQ(numbers_digest(j.dump()), digest);
}

TEST(NumbersDigest, ANumberMovedToAnotherPlaceChangesIt) {
  nlohmann::json j = nlohmann::json::parse(a_result_json());
  const std::string digest = numbers_digest(j.dump());
  std::swap(j["methods"]["fist"]["seeds"][0]["random"]["length"]["mean"],
            j["methods"]["fist"]["seeds"][1]["random"]["length"]["mean"]);
  EXPECT_NE(numbers_digest(j.dump()), digest);
}

}  // namespace
}  // namespace fist
