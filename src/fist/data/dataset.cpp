#include "fist/data/dataset.h"

#include <algorithm>
#include <cmath>

#include "fist/common/error.h"

namespace fist {

Precision parse_precision(const std::string& text) {
  if (text == "float32") return Precision::Float32;
  if (text == "float64") return Precision::Float64;
  throw Error("precision must be float32 or float64, got '" + text + "'");
}

void Dataset::reserve(int64_t rows) {
  observations.values.reserve(static_cast<size_t>(rows * observations.cols));
  actions.values.reserve(static_cast<size_t>(rows * actions.cols));
  rewards.reserve(static_cast<size_t>(rows));
  terminals.reserve(static_cast<size_t>(rows));
  timeouts.reserve(static_cast<size_t>(rows));
  for (auto& [name, info] : infos) info.values.reserve(static_cast<size_t>(rows * info.cols));
}

static void check_finite(const std::string& source, const std::string& key, const Array2D& a) {
  for (int64_t i = 0; i < a.rows; ++i)
    for (int64_t j = 0; j < a.cols; ++j)
      if (!std::isfinite(a.at(i, j)))
        throw Error(source + ": key '" + key + "' has a non-finite value (" + std::to_string(a.at(i, j)) +
                    ") at row " + std::to_string(i) + ", column " + std::to_string(j));
}

void Dataset::validate(const std::string& source) const {
  const int64_t n = observations.rows;
  auto expect_rows = [&](const std::string& key, int64_t rows) {
    if (rows != n)
      throw Error(source + ": key '" + key + "' has " + std::to_string(rows) + " rows but 'observations' has " +
                  std::to_string(n) + " (ragged dataset)");
  };
  if (observations.cols <= 0) throw Error(source + ": key 'observations' has no columns");
  if (static_cast<int64_t>(observations.values.size()) != n * observations.cols)
    throw Error(source + ": key 'observations' holds the wrong number of values");
  expect_rows("actions", actions.rows);
  if (actions.cols <= 0) throw Error(source + ": key 'actions' has no columns");
  expect_rows("rewards", static_cast<int64_t>(rewards.size()));
  expect_rows("terminals", static_cast<int64_t>(terminals.size()));
  expect_rows("timeouts", static_cast<int64_t>(timeouts.size()));
  for (const auto& [name, info] : infos) expect_rows("infos/" + name, info.rows);
  check_finite(source, "observations", observations);
  check_finite(source, "actions", actions);
  for (size_t i = 0; i < rewards.size(); ++i)
    if (!std::isfinite(rewards[i]))
      throw Error(source + ": key 'rewards' has a non-finite value at row " + std::to_string(i));
  for (const auto& [name, info] : infos) check_finite(source, "infos/" + name, info);
  for (size_t i = 0; i < terminals.size(); ++i)
    if (terminals[i] > 1) throw Error(source + ": key 'terminals' must be 0 or 1, row " + std::to_string(i));
  for (size_t i = 0; i < timeouts.size(); ++i)
    if (timeouts[i] > 1) throw Error(source + ": key 'timeouts' must be 0 or 1, row " + std::to_string(i));
  if (!observation_keys.empty()) {
    int64_t columns = 0;
    std::string keys;
    for (const auto& part : observation_keys) {
      columns += part.columns;
      keys += (keys.empty() ? "" : ", ") + part.key + " (" + std::to_string(part.columns) + ")";
    }
    if (columns != observations.cols)
      throw Error(source + ": the observation keys " + keys + " fill " + std::to_string(columns) +
                  " columns but 'observations' has " + std::to_string(observations.cols));
  }
  if (final_observations.rows > 0) {
    const auto episodes = static_cast<int64_t>(split_episodes(*this).size());
    if (final_observations.rows != episodes || final_observations.cols != observations.cols)
      throw Error(source + ": 'final_observations' is " + std::to_string(final_observations.rows) + " x " +
                  std::to_string(final_observations.cols) + "; expected one row per episode, " +
                  std::to_string(episodes) + " x " + std::to_string(observations.cols));
    check_finite(source, "final_observations", final_observations);
  }
}

bool Dataset::operator==(const Dataset& o) const {
  return observations == o.observations && actions == o.actions && rewards == o.rewards &&
         terminals == o.terminals && timeouts == o.timeouts && infos == o.infos && precision == o.precision;
}

void add_final_observation(Dataset& data, const double* observation) {
  Array2D& f = data.final_observations;
  if (f.rows == 0) f = Array2D(0, data.observation_dim());
  for (int64_t k = 0; k < f.cols; ++k)
    f.values.push_back(data.precision == Precision::Float32 ? static_cast<double>(static_cast<float>(observation[k]))
                                                            : observation[k]);
  ++f.rows;
}

std::vector<Episode> split_episodes(const Dataset& data, const EpisodeSplitOptions& options) {
  std::vector<Episode> episodes;
  const int64_t n = data.size();
  const int dims = std::min<int>(options.position_dims, static_cast<int>(data.observation_dim()));
  int64_t begin = 0;
  for (int64_t t = 0; t < n; ++t) {
    bool ends = (options.on_terminals && data.terminals[t]) || (options.on_timeouts && data.timeouts[t]);
    if (!ends && options.position_jump > 0 && t + 1 < n) {
      double d2 = 0;
      for (int k = 0; k < dims; ++k) {
        const double d = data.observations.at(t + 1, k) - data.observations.at(t, k);
        d2 += d * d;
      }
      ends = d2 > options.position_jump * options.position_jump;
    }
    if (ends || t + 1 == n) {
      episodes.push_back({begin, t + 1});
      begin = t + 1;
    }
  }
  return episodes;
}

Dataset select_episodes(const Dataset& data, const std::vector<Episode>& episodes) {
  Dataset out;
  out.precision = data.precision;
  int64_t rows = 0;
  for (const auto& e : episodes) rows += e.length();
  out.observations = Array2D(0, data.observation_dim());
  out.actions = Array2D(0, data.action_dim());
  for (const auto& [name, info] : data.infos) out.infos[name] = Array2D(0, info.cols);
  out.reserve(rows);
  auto append_rows = [](Array2D& dst, const Array2D& src, const Episode& e) {
    dst.values.insert(dst.values.end(), src.values.begin() + e.begin * src.cols,
                      src.values.begin() + e.end * src.cols);
    dst.rows += e.length();
  };
  for (const auto& e : episodes) {
    append_rows(out.observations, data.observations, e);
    append_rows(out.actions, data.actions, e);
    for (const auto& [name, info] : data.infos) append_rows(out.infos[name], info, e);
    out.rewards.insert(out.rewards.end(), data.rewards.begin() + e.begin, data.rewards.begin() + e.end);
    out.terminals.insert(out.terminals.end(), data.terminals.begin() + e.begin, data.terminals.begin() + e.end);
    out.timeouts.insert(out.timeouts.end(), data.timeouts.begin() + e.begin, data.timeouts.begin() + e.end);
    if (e.length() > 0 && !out.terminals.back()) out.timeouts.back() = 1;
  }
  out.observation_keys = data.observation_keys;
  out.dataset_id = data.dataset_id;
  if (data.final_observations.rows > 0) {
    // An episode that ends where one of the data's ends has its recorded final observation; one
    // cut short continues in the data's next row.
    std::vector<int64_t> ends;
    for (const Episode& e : split_episodes(data)) ends.push_back(e.end);
    out.final_observations = Array2D(0, data.observation_dim());
    for (const auto& e : episodes) {
      if (e.length() == 0) continue;
      const auto it = std::lower_bound(ends.begin(), ends.end(), e.end);
      const double* row = it != ends.end() && *it == e.end ? data.final_observations.row(it - ends.begin())
                                                           : data.observations.row(e.end);
      out.final_observations.values.insert(out.final_observations.values.end(), row, row + data.observation_dim());
      ++out.final_observations.rows;
    }
  }
  return out;
}

Dataset concatenate(const std::vector<Dataset>& parts) {
  if (parts.empty()) return Dataset{};
  Dataset out;
  const Dataset& first = parts.front();
  out.precision = first.precision;
  out.observations = Array2D(0, first.observation_dim());
  out.actions = Array2D(0, first.action_dim());
  for (const auto& [name, info] : first.infos) out.infos[name] = Array2D(0, info.cols);
  auto append = [](Array2D& dst, const Array2D& src, const std::string& key) {
    if (src.cols != dst.cols) throw Error("cannot concatenate datasets: '" + key + "' widths differ");
    dst.values.insert(dst.values.end(), src.values.begin(), src.values.end());
    dst.rows += src.rows;
  };
  for (const auto& part : parts) {
    if (part.infos.size() != out.infos.size() || part.precision != out.precision)
      throw Error("cannot concatenate datasets with different infos or precision");
    append(out.observations, part.observations, "observations");
    append(out.actions, part.actions, "actions");
    for (auto& [name, info] : out.infos) {
      const auto it = part.infos.find(name);
      if (it == part.infos.end()) throw Error("cannot concatenate datasets: one lacks 'infos/" + name + "'");
      append(info, it->second, "infos/" + name);
    }
    out.rewards.insert(out.rewards.end(), part.rewards.begin(), part.rewards.end());
    out.terminals.insert(out.terminals.end(), part.terminals.begin(), part.terminals.end());
    out.timeouts.insert(out.timeouts.end(), part.timeouts.begin(), part.timeouts.end());
    if (part.observation_keys != first.observation_keys)
      throw Error("cannot concatenate datasets whose observations come from different keys");
  }
  out.observation_keys = first.observation_keys;
  const bool all_final = std::all_of(parts.begin(), parts.end(), [](const Dataset& p) {
    return p.final_observations.rows > 0 || p.size() == 0;
  });
  if (all_final) {
    out.final_observations = Array2D(0, first.observation_dim());
    for (const auto& part : parts)
      if (part.final_observations.rows > 0) append(out.final_observations, part.final_observations, "final_observations");
  }
  const bool same_id = std::all_of(parts.begin(), parts.end(), [&](const Dataset& p) { return p.dataset_id == first.dataset_id; });
  if (same_id) out.dataset_id = first.dataset_id;
  return out;
}

}  // namespace fist
