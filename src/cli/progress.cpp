// The progress line of long commands (src/cli/progress.hpp).
#include "cli/progress.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>

namespace ratbody::cli {
namespace {

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

constexpr double kTerminalInterval = 0.2;  // redraws per second on a terminal: at most 5

}  // namespace

Progress::Progress(std::string what, size_t total)
    : Progress(std::move(what), total, isatty(fileno(stderr)) != 0,
               [](const std::string& s) {
                 std::fputs(s.c_str(), stderr);
                 std::fflush(stderr);
               },
               steady_seconds) {}

Progress::Progress(std::string what, size_t total, bool terminal, Sink sink, Clock clock, double log_interval_s)
    : what_(std::move(what)), total_(total), terminal_(terminal), sink_(std::move(sink)), clock_(std::move(clock)),
      interval_s_(terminal ? kTerminalInterval : log_interval_s) {
  start_ = last_shown_ = clock_();
}

Progress::~Progress() {
  if (terminal_ && shown_ && !finished_) sink_("\n");  // an exception left the line open: end it
}

std::string Progress::duration(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "?";
  char buf[48];
  const long t = std::lround(s);
  if (t < 60) std::snprintf(buf, sizeof buf, "%ld s", t);
  else if (t < 3600) std::snprintf(buf, sizeof buf, "%ld min %02ld s", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ld h %02ld min", t / 3600, (t % 3600) / 60);
  return buf;
}

std::string Progress::line(const std::string& what, size_t done, size_t total, double elapsed_s) {
  char buf[160];
  const double share = total ? 100.0 * double(done) / double(total) : 100.0;
  std::snprintf(buf, sizeof buf, "%s: %zu/%zu frames (%.0f %%)", what.c_str(), done, total, std::floor(share));
  std::string s = buf;
  if (done > 0 && elapsed_s > 0) {
    const double rate = double(done) / elapsed_s;
    std::snprintf(buf, sizeof buf, ", %.1f frames/s", rate);
    s += buf;
    s += done < total ? ", " + duration(double(total - done) / rate) + " left" : ", " + duration(elapsed_s) + " in all";
  }
  return s;
}

void Progress::show(bool force) {
  const double now = clock_();
  if (!force && now - last_shown_ < interval_s_) return;
  last_shown_ = now;
  shown_done_ = done_;
  const std::string l = line(what_, done_, total_, now - start_);
  if (terminal_) sink_("\r" + l + "\033[K");
  else sink_(l + "\n");
  shown_ = true;
}

void Progress::advance(size_t n) {
  done_ += n;
  show(false);
}

void Progress::finish() {
  if (finished_) return;
  // On a terminal the last state stays on screen; in a log, a final line only where progress lines were written.
  if ((terminal_ || shown_) && !(shown_ && shown_done_ == done_)) show(true);  // the last state, once
  if (terminal_) sink_("\n");
  finished_ = true;
}

}  // namespace ratbody::cli
