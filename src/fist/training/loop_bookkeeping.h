#pragma once
// What every trainer's loop keeps besides the model: the metric means of each log interval (saved
// in checkpoints, so that a resumed run logs what an uninterrupted one would), the session's timing
// and progress line, and the checks of each step (non-finite losses and parameters).
#include <torch/torch.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "fist/common/progress.h"
#include "fist/training/training_config.h"

namespace fist {

// Throws fist::Error("<what>: loss term '<name>' became <NaN|Inf> at step <step> ...") on the first
// non-finite value (the "total" entry, when others are present, is checked last so that the error
// names the term at fault).
void check_finite_losses(const std::vector<std::pair<std::string, double>>& values, int64_t step,
                         const std::string& what);
// True when every parameter and buffer of `module` is finite.
bool all_finite(const torch::nn::Module& module);

// Sets every parameter's gradient to undefined (cheaper than zeroing: backward then writes fresh
// gradients instead of accumulating into zeros).
void clear_gradients(const std::vector<torch::Tensor>& parameters);



// Metric means over each log interval and the last logged values; saved in checkpoints (as JSON)
// so that a resumed run logs exactly what an uninterrupted one would.
struct LoopBookkeeping {
  int64_t step = 0;               // steps completed
  double elapsed_before = 0;      // training seconds of earlier sessions
  std::vector<std::pair<std::string, double>> sums;  // current interval, in the order the terms come
  int64_t count = 0;
  std::vector<std::pair<std::string, double>> latest;  // the last step's values (progress line)
  std::map<std::string, double> last_train, last_validation;

  void accumulate(const std::vector<std::pair<std::string, double>>& values);
  // Means over the interval (in order); they become last_train and the interval restarts.
  std::vector<std::pair<std::string, double>> finish_interval();
  std::map<std::string, double> final_metrics() const;  // last_train and last_validation together
  std::string to_json(double elapsed_total) const;
  static LoopBookkeeping from_json(const std::string& text, int64_t step, const std::string& source);
};

// Session timing, windows/s between log lines, and the progress line (fist::Progress) with the
// step, the latest loss terms and windows/s.
class LoopTimer {
 public:
  // `unit` names what a batch holds in the progress line ("windows", "pairs").
  LoopTimer(const LoopBookkeeping& book, int64_t total_steps, int64_t batch_size, const std::string& label,
            bool progress, const std::string& unit = "windows");
  double elapsed() const;  // earlier sessions plus this one, seconds
  // Training windows per second since the previous call (or the session start).
  double windows_per_second(int64_t step);
  void tick(int64_t step, const LoopBookkeeping& book);
  void finish(const LoopBookkeeping& book);

 private:
  std::string extra(int64_t step, const LoopBookkeeping& book) const;
  using Clock = std::chrono::steady_clock;
  double elapsed_before_;
  int64_t first_step_, total_steps_, batch_size_;
  Clock::time_point session_start_, interval_start_, last_progress_;
  int64_t interval_first_step_;
  std::string unit_;
  Progress progress_;
};

// The result of a run at `steps`: its wall time and last metrics (model_path left to the caller).
TrainingResult training_result_at(int64_t steps, const LoopTimer& timer, const LoopBookkeeping& book);

}  // namespace fist
