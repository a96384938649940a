#include "fist/data/dataset_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>

namespace fist {
namespace {

struct Stats {
  int64_t count = 0;
  double min = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
  double mean = std::numeric_limits<double>::quiet_NaN();
  double sum = 0.0;
};

class StatsAccumulator {
 public:
  void add(double x) {
    if (count_ == 0) min_ = max_ = x;
    min_ = std::min(min_, x);
    max_ = std::max(max_, x);
    sum_ += x;
    ++count_;
  }
  Stats stats() const {
    Stats s;
    s.count = count_;
    s.sum = sum_;
    if (count_ > 0) {
      s.min = min_;
      s.max = max_;
      s.mean = sum_ / static_cast<double>(count_);
    }
    return s;
  }

 private:
  int64_t count_ = 0;
  double min_ = 0, max_ = 0, sum_ = 0;
};

// One pass over the rows, all columns at once (row-major data).
std::vector<Stats> column_stats(const Array2D& a) {
  std::vector<StatsAccumulator> acc(static_cast<size_t>(a.cols));
  for (int64_t i = 0; i < a.rows; ++i) {
    const double* row = a.row(i);
    for (int64_t j = 0; j < a.cols; ++j) acc[static_cast<size_t>(j)].add(row[j]);
  }
  std::vector<Stats> out;
  for (const auto& s : acc) out.push_back(s.stats());
  return out;
}

template <typename Values>
Stats series_stats(const Values& values) {
  StatsAccumulator acc;
  for (const auto& v : values) acc.add(static_cast<double>(v));
  return acc.stats();
}

int64_t count_set(const std::vector<uint8_t>& flags) {
  return std::count_if(flags.begin(), flags.end(), [](uint8_t f) { return f != 0; });
}

const char* precision_name(Precision p) { return p == Precision::Float64 ? "float64" : "float32"; }

std::string format(const char* fmt, double a, double b, double c) {
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, fmt, a, b, c);
  return buffer;
}

// NaN (statistics of nothing) becomes JSON null rather than an invalid number.
nlohmann::json number_or_null(double x) { return std::isnan(x) ? nlohmann::json(nullptr) : nlohmann::json(x); }

nlohmann::json stats_json(const Stats& s) {
  return {{"min", number_or_null(s.min)}, {"mean", number_or_null(s.mean)}, {"max", number_or_null(s.max)}};
}

void append_table(std::string& out, const std::string& title, const std::vector<Stats>& stats) {
  out += title + " (per dimension):\n";
  out += "     dim          min         mean          max\n";
  for (size_t j = 0; j < stats.size(); ++j) {
    char index[32];
    std::snprintf(index, sizeof index, "%8zu", j);
    out += index + format(" %12.6g %12.6g %12.6g\n", stats[j].min, stats[j].mean, stats[j].max);
  }
}

Stats episode_length_stats(const std::vector<Episode>& episodes) {
  StatsAccumulator acc;
  for (const auto& e : episodes) acc.add(static_cast<double>(e.length()));
  return acc.stats();
}

}  // namespace

std::string describe_dataset(const std::string& path, const Dataset& data, const std::vector<Episode>& episodes) {
  std::string out;
  out += "file:         " + path + "\n";
  out += "rows:         " + std::to_string(data.size()) + " (stored as " + precision_name(data.precision) + ")\n";
  if (!data.dataset_id.empty()) out += "dataset id:   " + data.dataset_id + "\n";
  out += "observations: " + std::to_string(data.observation_dim()) + " dimensions";
  for (size_t k = 0; k < data.observation_keys.size(); ++k)
    out += (k ? ", " : " from keys ") + data.observation_keys[k].key + " (" +
           std::to_string(data.observation_keys[k].columns) + ")";
  out += "\n";
  out += "actions:      " + std::to_string(data.action_dim()) + " dimensions\n";
  out += "flags:        " + std::to_string(count_set(data.terminals)) + " terminals, " +
         std::to_string(count_set(data.timeouts)) + " timeouts set\n";
  const Stats lengths = episode_length_stats(episodes);
  out += "episodes:     " + std::to_string(episodes.size());
  if (!episodes.empty()) out += format(", length min %.0f / mean %.1f / max %.0f", lengths.min, lengths.mean, lengths.max);
  out += "\n";
  const Stats rewards = series_stats(data.rewards);
  out += "rewards:      " + format("min %.6g / mean %.6g / max %.6g", rewards.min, rewards.mean, rewards.max) +
         format(" / sum %.6g\n", rewards.sum, 0, 0);
  out += "infos:        ";
  if (data.infos.empty()) out += "none";
  bool first = true;
  for (const auto& [name, info] : data.infos) {
    out += (first ? "" : ", ") + name + " (" + std::to_string(info.cols) + ")";
    first = false;
  }
  out += "\n\n";
  append_table(out, "observations", column_stats(data.observations));
  out += "\n";
  append_table(out, "actions", column_stats(data.actions));
  return out;
}

nlohmann::json dataset_summary_json(const std::string& path, const Dataset& data, const std::vector<Episode>& episodes) {
  nlohmann::json j;
  j["path"] = path;
  j["rows"] = data.size();
  j["observation_dim"] = data.observation_dim();
  j["action_dim"] = data.action_dim();
  j["precision"] = precision_name(data.precision);
  if (!data.dataset_id.empty()) j["dataset_id"] = data.dataset_id;
  if (!data.observation_keys.empty()) {
    nlohmann::json keys = nlohmann::json::array();
    for (const auto& part : data.observation_keys) keys.push_back({{"key", part.key}, {"columns", part.columns}});
    j["observation_keys"] = keys;
  }
  j["final_observations"] = data.final_observations.rows > 0;
  j["terminals"] = count_set(data.terminals);
  j["timeouts"] = count_set(data.timeouts);
  j["episodes"] = {{"count", episodes.size()}, {"length", stats_json(episode_length_stats(episodes))}};
  const Stats rewards = series_stats(data.rewards);
  nlohmann::json reward_json = stats_json(rewards);
  reward_json["sum"] = rewards.sum;
  j["rewards"] = reward_json;
  auto per_dimension = [](const Array2D& a) {
    nlohmann::json dims = nlohmann::json::array();
    for (const Stats& s : column_stats(a)) dims.push_back(stats_json(s));
    return dims;
  };
  j["observations"] = per_dimension(data.observations);
  j["actions"] = per_dimension(data.actions);
  nlohmann::json infos = nlohmann::json::object();
  for (const auto& [name, info] : data.infos) infos[name] = info.cols;
  j["infos"] = infos;
  return j;
}

}  // namespace fist
