#include "fist/training/loop_bookkeeping.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"

namespace fist {

void check_finite_losses(const std::vector<std::pair<std::string, double>>& values, int64_t step,
                         const std::string& what) {
  auto check = [&](const std::pair<std::string, double>& v) {
    if (!std::isfinite(v.second))
      throw Error(what + ": loss term '" + v.first + "' became " + (std::isnan(v.second) ? "NaN" : "Inf") +
                  " at step " + std::to_string(step) +
                  "; training stopped (the last checkpoint written before it is kept)");
  };
  for (const auto& v : values)
    if (v.first != "total") check(v);
  for (const auto& v : values)
    if (v.first == "total") check(v);
}

bool all_finite(const torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  for (const auto& p : module.parameters())
    if (!torch::isfinite(p).all().item<bool>()) return false;
  for (const auto& b : module.buffers())
    if (b.is_floating_point() && !torch::isfinite(b).all().item<bool>()) return false;
  return true;
}

void clear_gradients(const std::vector<torch::Tensor>& parameters) {
  for (auto p : parameters) p.mutable_grad() = torch::Tensor();
}


void LoopBookkeeping::accumulate(const std::vector<std::pair<std::string, double>>& values) {
  latest = values;
  for (const auto& [name, value] : values) {
    auto it = std::find_if(sums.begin(), sums.end(), [&](const auto& s) { return s.first == name; });
    if (it == sums.end())
      sums.emplace_back(name, value);
    else
      it->second += value;
  }
  ++count;
}

std::vector<std::pair<std::string, double>> LoopBookkeeping::finish_interval() {
  std::vector<std::pair<std::string, double>> means;
  if (count == 0) return means;
  last_train.clear();
  for (const auto& [name, sum] : sums) {
    means.emplace_back(name, sum / static_cast<double>(count));
    last_train[name] = means.back().second;
  }
  sums.clear();
  count = 0;
  return means;
}

std::map<std::string, double> LoopBookkeeping::final_metrics() const {
  std::map<std::string, double> out = last_train;
  for (const auto& [k, v] : last_validation) out[k] = v;
  return out;
}

std::string LoopBookkeeping::to_json(double elapsed_total) const {
  nlohmann::ordered_json j;
  j["elapsed"] = elapsed_total;
  j["count"] = count;
  auto pairs = nlohmann::ordered_json::array();
  for (const auto& [k, v] : sums) pairs.push_back({k, v});
  j["sums"] = pairs;
  j["last_train"] = last_train;
  j["last_validation"] = last_validation;
  return j.dump();
}

LoopBookkeeping LoopBookkeeping::from_json(const std::string& text, int64_t step, const std::string& source) {
  LoopBookkeeping b;
  b.step = step;
  try {
    const auto j = nlohmann::json::parse(text);
    b.elapsed_before = j.at("elapsed").get<double>();
    b.count = j.at("count").get<int64_t>();
    for (const auto& p : j.at("sums")) b.sums.emplace_back(p.at(0).get<std::string>(), p.at(1).get<double>());
    b.last_train = j.at("last_train").get<std::map<std::string, double>>();
    b.last_validation = j.at("last_validation").get<std::map<std::string, double>>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": malformed trainer state in checkpoint: " + e.what());
  }
  return b;
}

LoopTimer::LoopTimer(const LoopBookkeeping& book, int64_t total_steps, int64_t batch_size, const std::string& label,
                     bool progress, const std::string& unit)
    : elapsed_before_(book.elapsed_before),
      first_step_(book.step),
      total_steps_(total_steps),
      batch_size_(batch_size),
      session_start_(Clock::now()),
      interval_start_(session_start_),
      last_progress_(session_start_),
      interval_first_step_(book.step),
      unit_(unit),
      progress_(book.step > 0 ? label + " (resumed at step " + std::to_string(book.step) + ")" : label,
                total_steps - book.step, "steps", progress && total_steps > book.step) {}

double LoopTimer::elapsed() const {
  return elapsed_before_ + std::chrono::duration<double>(Clock::now() - session_start_).count();
}

double LoopTimer::windows_per_second(int64_t step) {
  const auto now = Clock::now();
  const double seconds = std::chrono::duration<double>(now - interval_start_).count();
  const double rate =
      seconds > 0 ? static_cast<double>((step - interval_first_step_) * batch_size_) / seconds : 0.0;
  interval_start_ = now;
  interval_first_step_ = step;
  return rate;
}

std::string LoopTimer::extra(int64_t step, const LoopBookkeeping& book) const {
  std::string s = "step " + std::to_string(step) + "/" + std::to_string(total_steps_);
  char buf[64];
  for (const auto& [name, value] : book.latest) {
    std::snprintf(buf, sizeof buf, "  %s %.4g", name.c_str(), value);
    s += buf;
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - session_start_).count();
  if (seconds > 0 && step > first_step_) {
    std::snprintf(buf, sizeof buf, "  %.0f %s/s", static_cast<double>((step - first_step_) * batch_size_) / seconds,
                  unit_.c_str());
    s += buf;
  }
  return s;
}

TrainingResult training_result_at(int64_t steps, const LoopTimer& timer, const LoopBookkeeping& book) {
  TrainingResult r;
  r.steps = steps;
  r.wall_seconds = timer.elapsed();
  r.final_metrics = book.final_metrics();
  return r;
}

void LoopTimer::tick(int64_t step, const LoopBookkeeping& book) {
  const auto now = Clock::now();
  if (step < total_steps_ && std::chrono::duration<double>(now - last_progress_).count() < 0.25) return;
  last_progress_ = now;
  const std::string line = extra(step, book);
  progress_.tick(step - first_step_, line);
}

void LoopTimer::finish(const LoopBookkeeping& book) { progress_.finish(extra(book.step, book)); }

}  // namespace fist
