#pragma once
// The per-start table of one protocol (per_start.csv beside result.json): a row per seed and start
// with the start state, then the reference's and every method's per-start means.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace fist {

class PerStartTable {
 public:
  // `means[start][metric]` of `who` ("reference" or a method) on `seed`'s starts; `name_columns`
  // (the first seed's) adds its columns, "<who>:<metric>".
  void add(uint64_t seed, const std::string& who, const std::vector<std::string>& metrics,
           const std::vector<std::vector<double>>& means, bool name_columns);
  // The CSV text; `starts_of(seed)` gives that seed's start states.
  std::string csv(size_t state_size, const std::function<const std::vector<std::vector<double>>&(uint64_t)>& starts_of) const;

 private:
  std::vector<std::string> columns_;
  std::map<std::pair<uint64_t, size_t>, std::vector<double>> values_;  // (seed, start) -> columns
};

}  // namespace fist
