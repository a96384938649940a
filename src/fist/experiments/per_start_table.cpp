#include "fist/experiments/per_start_table.h"

#include <sstream>

namespace fist {

void PerStartTable::add(uint64_t seed, const std::string& who, const std::vector<std::string>& metrics,
                        const std::vector<std::vector<double>>& means, bool name_columns) {
  if (name_columns)
    for (const auto& m : metrics) columns_.push_back(who + ":" + m);
  for (size_t s = 0; s < means.size(); ++s) {
    auto& row = values_[{seed, s}];
    row.insert(row.end(), means[s].begin(), means[s].end());
  }
}

std::string PerStartTable::csv(size_t state_size,
                               const std::function<const std::vector<std::vector<double>>&(uint64_t)>& starts_of) const {
  std::ostringstream csv;
  csv << "seed,start";
  for (size_t k = 0; k < state_size; ++k) csv << ",state" << k;
  for (const auto& c : columns_) csv << ',' << c;
  csv << '\n';
  for (const auto& [key, values] : values_) {
    csv << key.first << ',' << key.second;
    for (double v : starts_of(key.first).at(key.second)) csv << ',' << v;
    for (double v : values) csv << ',' << v;
    csv << '\n';
  }
  return csv.str();
}

}  // namespace fist
