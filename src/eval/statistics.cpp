// Error statistics (mean, median, p90 by linear interpolation) and the Evaluation's checks and grouping.
#include <algorithm>
#include <cmath>
#include <climits>
#include <cstdint>
#include <iterator>
#include <map>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <string>
#include <tuple>
#include <vector>

#include "ratbody/error.hpp"
#include "ratbody/eval/report.hpp"

namespace ratbody::eval {

double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) throw InputError("percentile of no values");
  if (!(q >= 0.0 && q <= 1.0)) throw InputError("percentile q = " + std::to_string(q) + " is outside [0, 1]");
  const double h = static_cast<double>(sorted.size() - 1) * q;
  const size_t k = static_cast<size_t>(std::floor(h));
  if (k + 1 >= sorted.size()) return sorted.back();
  return sorted[k] + (h - static_cast<double>(k)) * (sorted[k + 1] - sorted[k]);
}

Stats compute_stats(std::vector<double> values, const std::string& what) {
  if (values.empty()) throw InputError(what + ": no values");
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i])) throw InputError(what + ": value " + std::to_string(i) + " is not finite");
  std::sort(values.begin(), values.end());
  double sum = 0.0;  // ascending order: the same sum whatever order the samples came in
  for (double v : values) sum += v;
  Stats s;
  s.count = values.size();
  s.mean = sum / static_cast<double>(values.size());
  s.median = percentile(values, 0.5);
  s.p90 = percentile(values, 0.9);
  s.min = values.front();
  s.max = values.back();
  return s;
}

namespace {

void check_name(const std::string& kind, const std::string& name) {
  if (name.empty()) throw InputError("evaluation: empty " + kind + " name");
  if (name.find_first_of("\r\n") != std::string::npos)
    throw InputError("evaluation: " + kind + " name '" + name + "' has a line break");
}

using Tag = std::tuple<uint32_t, uint32_t, int64_t>;  // rat, point, frame

std::string describe(const Evaluation& ev, const Tag& t) {
  return "rat '" + ev.rats()[std::get<0>(t)] + "', point '" + ev.points()[std::get<1>(t)] + "', frame " +
         std::to_string(std::get<2>(t));
}

// The method's tags, sorted; InputError on a repeated tag.
std::vector<Tag> sorted_tags(const Evaluation& ev, size_t m) {
  std::vector<Tag> tags;
  tags.reserve(ev.samples(m).size());
  for (const auto& s : ev.samples(m)) tags.emplace_back(s.rat, s.point, s.frame);
  std::sort(tags.begin(), tags.end());
  const auto dup = std::adjacent_find(tags.begin(), tags.end());
  if (dup != tags.end())
    throw InputError("evaluation: method '" + ev.methods()[m] + "' has more than one sample for " + describe(ev, *dup));
  return tags;
}

}  // namespace

uint32_t Evaluation::intern(std::vector<std::string>& names, std::unordered_map<std::string, uint32_t>& index,
                            const std::string& name) {
  const auto [it, inserted] = index.emplace(name, static_cast<uint32_t>(names.size()));
  if (inserted) names.push_back(name);
  return it->second;
}

void Evaluation::add_method(const std::string& method) {
  check_name("method", method);
  const uint32_t m = intern(methods_, method_index_, method);
  if (m >= samples_.size()) samples_.resize(m + 1);
}

void Evaluation::add(const std::string& method, const std::string& rat, const std::string& point, int64_t frame,
                     double error_mm) {
  check_name("method", method);
  check_name("rat", rat);
  check_name("point", point);
  // The message is built only on failure: add() runs once per sample.
  auto fail = [&](const std::string& what) {
    throw InputError("evaluation: method '" + method + "', rat '" + rat + "', point '" + point + "', frame " +
                     std::to_string(frame) + ": " + what);
  };
  if (frame < 0) fail("negative frame number");
  if (!std::isfinite(error_mm)) fail("error is not finite (" + std::to_string(error_mm) + ")");
  if (error_mm < 0.0) fail("negative L2 error " + std::to_string(error_mm));
  add_method(method);
  const uint32_t m = method_index_.at(method);
  samples_[m].push_back({intern(rats_, rat_index_, rat), intern(points_, point_index_, point), frame, error_mm});
}

namespace {
std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<size_t> order(v.size());
  for (size_t i = 0; i < v.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    for (size_t k = i; k <= j; ++k) r[order[k]] = 0.5 * double(i + j) + 1;
    i = j + 1;
  }
  return r;
}
}  // namespace

double spearman(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) throw InputError("spearman: " + std::to_string(x.size()) + " values against " + std::to_string(y.size()));
  if (x.size() < 2) return 0;
  const auto rx = ranks(x), ry = ranks(y);
  const double n = double(x.size()), mean = (n + 1) / 2;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < rx.size(); ++i) {
    sxy += (rx[i] - mean) * (ry[i] - mean), sxx += (rx[i] - mean) * (rx[i] - mean), syy += (ry[i] - mean) * (ry[i] - mean);
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0;
}

const MethodSummary& Summary::method(const std::string& name) const {
  for (const auto& m : methods)
    if (m.name == name) return m;
  throw InputError("evaluation summary: no method '" + name + "'");
}

Summary summarize(const Evaluation& ev) {
  for (size_t i = 0; i < ev.details.size(); ++i) {
    const std::string& key = ev.details[i].first;
    if (key.empty()) throw InputError("evaluation: details entry " + std::to_string(i) + " has an empty key");
    for (size_t k = 0; k < i; ++k)
      if (ev.details[k].first == key) throw InputError("evaluation: details key '" + key + "' given twice");
  }
  const auto& methods = ev.methods();
  if (methods.empty()) throw InputError("evaluation: no methods");
  for (size_t m = 0; m < methods.size(); ++m)
    if (ev.samples(m).empty()) throw InputError("evaluation: method '" + methods[m] + "' has no samples");

  // Every method must be measured on the same (rat, point, frame) tags as the first.
  const std::vector<Tag> ref = sorted_tags(ev, 0);
  for (size_t m = 1; m < methods.size(); ++m) {
    const std::vector<Tag> tags = sorted_tags(ev, m);
    if (tags == ref) continue;
    std::vector<Tag> only_ref, only_this;
    std::set_difference(ref.begin(), ref.end(), tags.begin(), tags.end(), std::back_inserter(only_ref));
    std::set_difference(tags.begin(), tags.end(), ref.begin(), ref.end(), std::back_inserter(only_this));
    const std::string counts = " (" + std::to_string(tags.size()) + " samples against " + std::to_string(ref.size()) +
                               "; every method needs the same rat/point/frame tags)";
    if (!only_ref.empty())
      throw InputError("evaluation: method '" + methods[m] + "' has no sample for " + describe(ev, only_ref.front()) +
                       ", which method '" + methods[0] + "' has" + counts);
    throw InputError("evaluation: method '" + methods[m] + "' has a sample for " + describe(ev, only_this.front()) +
                     ", which method '" + methods[0] + "' lacks" + counts);
  }

  Summary out;
  {
    std::vector<std::pair<uint32_t, int64_t>> frames;
    for (const auto& t : ref) frames.emplace_back(std::get<0>(t), std::get<2>(t));
    std::sort(frames.begin(), frames.end());
    out.num_frames = static_cast<size_t>(std::unique(frames.begin(), frames.end()) - frames.begin());
  }
  for (size_t m = 0; m < methods.size(); ++m) {
    const auto& samples = ev.samples(m);
    std::vector<double> all;
    std::vector<std::vector<double>> by_rat(ev.rats().size()), by_point(ev.points().size());
    all.reserve(samples.size());
    for (const auto& s : samples) {
      all.push_back(s.error_mm);
      by_rat[s.rat].push_back(s.error_mm);
      by_point[s.point].push_back(s.error_mm);
    }
    MethodSummary ms;
    ms.name = methods[m];
    ms.overall = compute_stats(std::move(all), "method '" + ms.name + "'");
    for (size_t r = 0; r < by_rat.size(); ++r)
      if (!by_rat[r].empty())
        ms.per_rat.push_back({ev.rats()[r], compute_stats(std::move(by_rat[r]), "rat '" + ev.rats()[r] + "'")});
    for (size_t p = 0; p < by_point.size(); ++p)
      if (!by_point[p].empty())
        ms.per_point.push_back(
            {ev.points()[p], compute_stats(std::move(by_point[p]), "point '" + ev.points()[p] + "'")});
    out.methods.push_back(std::move(ms));
  }
  // Worst windows: per rat, runs of window_frames consecutive scored frames.
  if (ev.window_frames < 1) throw InputError("evaluation: window_frames must be >= 1");
  out.window_frames = ev.window_frames;
  struct Run {
    uint32_t rat;
    int64_t first, last;
    size_t frames;
  };
  std::vector<Run> runs;
  {
    std::vector<std::vector<int64_t>> frames_of(ev.rats().size());
    for (const auto& t : ref) frames_of[std::get<0>(t)].push_back(std::get<2>(t));
    for (uint32_t r = 0; r < frames_of.size(); ++r) {
      auto& f = frames_of[r];
      std::sort(f.begin(), f.end());
      f.erase(std::unique(f.begin(), f.end()), f.end());
      if (f.empty()) continue;
      const size_t w = std::min(ev.window_frames, f.size());
      for (size_t a = 0; a + w <= f.size(); ++a) runs.push_back({r, f[a], f[a + w - 1], w});
    }
  }
  auto run_mean = [&](size_t m, const Run& run) {
    double sum = 0;
    size_t n = 0;
    for (const auto& s : ev.samples(m))
      if (s.rat == run.rat && s.frame >= run.first && s.frame <= run.last) sum += s.error_mm, ++n;
    return n ? sum / double(n) : 0.0;
  };
  std::vector<Run> worst(methods.size());
  for (size_t m = 0; m < methods.size(); ++m) {
    // Per rat, prefix sums over its frames make every run's mean O(1).
    std::map<std::pair<uint32_t, int64_t>, std::pair<double, size_t>> by_frame;
    for (const auto& s : ev.samples(m)) {
      auto& e = by_frame[{s.rat, s.frame}];
      e.first += s.error_mm, ++e.second;
    }
    std::map<std::pair<uint32_t, int64_t>, std::pair<double, size_t>> prefix;  // sums over the rat's frames <= key
    uint32_t rat = UINT32_MAX;
    double acc = 0;
    size_t cnt = 0;
    for (const auto& [key, e] : by_frame) {
      if (key.first != rat) rat = key.first, acc = 0, cnt = 0;
      acc += e.first, cnt += e.second;
      prefix[key] = {acc, cnt};
    }
    double best = -1;
    for (const Run& run : runs) {
      const auto hi = prefix.at({run.rat, run.last});
      auto it = prefix.find({run.rat, run.first});
      const auto lo = it == prefix.begin() || std::prev(it)->first.first != run.rat ? std::pair<double, size_t>{0, 0} : std::prev(it)->second;
      const size_t n = hi.second - lo.second;
      const double mean = n ? (hi.first - lo.first) / double(n) : 0;
      if (mean > best) best = mean, worst[m] = run;
    }
    Window& w = out.methods[m].worst_window;
    w.rat = ev.rats()[worst[m].rat], w.first_frame = worst[m].first, w.last_frame = worst[m].last, w.frames = worst[m].frames;
    w.mean = run_mean(m, worst[m]);
  }
  for (size_t m = 0; m < methods.size(); ++m) out.methods[m].on_first_worst_window = run_mean(m, worst[0]);
  for (size_t i = 0; i < ev.other_frames.size(); ++i) {
    const auto& o = ev.other_frames[i];
    if (o.method.empty() || o.frames.empty()) throw InputError("evaluation: other_frames entry " + std::to_string(i) + " has an empty name");
    if (!std::isfinite(o.mean_mm) || o.mean_mm < 0) throw InputError("evaluation: other_frames entry " + std::to_string(i) + " (" + o.method + ", " + o.frames + ") is not a finite error");
  }
  return out;
}

std::string summary_text(const Summary& s) {
  std::string out;
  char buf[128];
  for (const auto& m : s.methods) {
    std::snprintf(buf, sizeof buf, ": mean %.2f mm, median %.2f mm, p90 %.2f mm (n = %zu)\n", m.overall.mean,
                  m.overall.median, m.overall.p90, m.overall.count);
    out += m.name;
    out += buf;
  }
  return out;
}

}  // namespace ratbody::eval
