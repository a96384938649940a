#pragma once
// A progress line for long work: done/total, rate and ETA, on stderr. Redrawn in place on a
// terminal; on a pipe or log file, one line every few seconds so logs stay readable.
#include <chrono>
#include <cstdint>
#include <string>

namespace fist {

class Progress {
 public:
  // `unit` names what is counted ("transitions", "steps"); `total` may be 0 when unknown.
  Progress(std::string label, int64_t total, std::string unit, bool enabled = true);
  ~Progress();
  // Cheap to call every iteration: it only prints when enough time has passed.
  void update(int64_t done, const std::string& extra = "") {
    done_ = done;
    if ((++calls_ & 1023) == 0 || done == total_) maybe_print(extra, false);
  }
  // For slow loops (a training step): checks the clock on every call.
  void tick(int64_t done, const std::string& extra = "") {
    done_ = done;
    maybe_print(extra, false);
  }
  // Prints the final line (rate over the whole run).
  void finish(const std::string& extra = "");
  double elapsed_seconds() const;
  bool enabled() const { return enabled_; }  // false: prints nothing (--quiet)

 private:
  void maybe_print(const std::string& extra, bool force);
  std::string label_, unit_;
  int64_t total_, done_ = 0;
  uint64_t calls_ = 0;
  bool enabled_, tty_, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_print_;
};

std::string format_duration(double seconds);

}  // namespace fist
