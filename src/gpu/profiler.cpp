#include "gpu/profiler.hpp"

#include <algorithm>
#include <cstdio>
#include <vector>

namespace ratbody::gpu {

void Profiler::add(const std::string& label, double ns) {
  std::lock_guard lock(mutex_);
  Row& r = rows_[label];
  r.count++;
  r.total_ns += ns;
  r.max_ns = std::max(r.max_ns, ns);
}

std::string Profiler::report() const {
  std::lock_guard lock(mutex_);
  if (rows_.empty()) return {};
  std::vector<std::pair<std::string, Row>> rows(rows_.begin(), rows_.end());
  std::sort(rows.begin(), rows.end(), [](auto& a, auto& b) { return a.second.total_ns > b.second.total_ns; });
  double all = 0;
  for (auto& [_, r] : rows) all += r.total_ns;
  std::string out = "ratbody GPU profile (timestamp queries)\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-28s %10s %12s %12s %12s %7s\n", "kernel", "calls", "total ms", "mean us", "max us", "share");
  out += line;
  for (auto& [name, r] : rows) {
    std::snprintf(line, sizeof line, "%-28s %10llu %12.3f %12.2f %12.2f %6.1f%%\n", name.c_str(),
                  static_cast<unsigned long long>(r.count), r.total_ns * 1e-6, r.total_ns * 1e-3 / r.count,
                  r.max_ns * 1e-3, 100.0 * r.total_ns / all);
    out += line;
  }
  return out;
}

}  // namespace ratbody::gpu
