// A progress line for long commands (frames done, frames per second, time left), on stderr. On a terminal it is
// redrawn in place at most a few times a second; into a file or a pipe (a cluster job's log) a whole line is
// written at most once per `log_interval_s`, and a run shorter than that writes none, so logs stay readable.
//
//   Progress p("predict session_3", frames.size());
//   for (...) { work(chunk); p.advance(chunk.size()); }
//   p.finish();                        // ends the line on a terminal
#pragma once
#include <cstddef>
#include <cstdio>
#include <functional>
#include <string>

namespace ratbody::cli {

class Progress {
 public:
  using Clock = std::function<double()>;               // seconds, monotonic
  using Sink = std::function<void(const std::string&)>;  // writes text as it is

  // To stderr; a terminal when isatty(stderr).
  Progress(std::string what, size_t total);
  // For tests: the text goes to `sink`, the time comes from `clock`.
  Progress(std::string what, size_t total, bool terminal, Sink sink, Clock clock, double log_interval_s = 30);
  ~Progress();

  void advance(size_t n);
  void finish();

  // "what: 1200/54000 frames (2 %), 85.3 frames/s, 10 min 33 s left" (no rate or time before any frame is done).
  static std::string line(const std::string& what, size_t done, size_t total, double elapsed_s);
  // "4 s", "10 min 33 s", "2 h 05 min".
  static std::string duration(double seconds);

 private:
  void show(bool force);

  std::string what_;
  size_t total_, done_ = 0, shown_done_ = 0;
  bool terminal_, finished_ = false, shown_ = false;
  Sink sink_;
  Clock clock_;
  double interval_s_, start_, last_shown_;
};

}  // namespace ratbody::cli
