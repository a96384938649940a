#include "fist/common/progress.h"

#include <unistd.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>

namespace fist {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  char buf[32];
  const long s = static_cast<long>(std::lround(seconds));
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%lds", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s % 3600) / 60);
  return buf;
}

Progress::Progress(std::string label, int64_t total, std::string unit, bool enabled)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total), enabled_(enabled),
      tty_(isatty(STDERR_FILENO) != 0), start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() {
  if (!finished_ && tty_ && enabled_) std::fputc('\n', stderr);
}

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

static std::string format_rate(double rate) {
  char buf[32];
  if (rate >= 1e6)
    std::snprintf(buf, sizeof buf, "%.2fM", rate / 1e6);
  else if (rate >= 1e3)
    std::snprintf(buf, sizeof buf, "%.1fk", rate / 1e3);
  else
    std::snprintf(buf, sizeof buf, "%.1f", rate);
  return buf;
}

void Progress::maybe_print(const std::string& extra, bool force) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  if (!force && since < (tty_ ? 0.25 : 5.0)) return;
  last_print_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? done_ / elapsed : 0.0;
  char head[160];
  if (total_ > 0) {
    const double eta = rate > 0 ? (total_ - done_) / rate : NAN;
    std::snprintf(head, sizeof head, "[%s] %" PRId64 "/%" PRId64 " %s (%.1f%%)  %s %s/s  ETA %s",
                  label_.c_str(), done_, total_, unit_.c_str(), 100.0 * done_ / total_,
                  format_rate(rate).c_str(), unit_.c_str(),
                  format_duration(done_ >= total_ ? 0.0 : eta).c_str());
  } else {
    std::snprintf(head, sizeof head, "[%s] %" PRId64 " %s  %s %s/s  %s", label_.c_str(), done_,
                  unit_.c_str(), format_rate(rate).c_str(), unit_.c_str(),
                  format_duration(elapsed).c_str());
  }
  std::fprintf(stderr, tty_ ? "\r\033[K%s%s%s" : "%s%s%s\n", head, extra.empty() ? "" : "  ",
               extra.c_str());
  std::fflush(stderr);
}

void Progress::finish(const std::string& extra) {
  if (finished_) return;
  maybe_print(extra, true);
  if (enabled_ && tty_) std::fputc('\n', stderr);
  finished_ = true;
}

}  // namespace fist
