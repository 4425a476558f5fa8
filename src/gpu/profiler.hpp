// Per-kernel GPU time from timestamp queries, accumulated by label and printed as a table.
#pragma once
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

namespace ratbody::gpu {

class Profiler {
 public:
  bool enabled = false;
  void add(const std::string& label, double ns);
  std::string report() const;  // empty when nothing was timed

 private:
  struct Row {
    uint64_t count = 0;
    double total_ns = 0, max_ns = 0;
  };
  mutable std::mutex mutex_;
  std::map<std::string, Row> rows_;
};

}  // namespace ratbody::gpu
