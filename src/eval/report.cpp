// report.json, report.md and write_report: every file rendered in memory first, then written through
// NAME.tmp and a rename.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "ratbody/error.hpp"
#include "ratbody/eval/report.hpp"

namespace ratbody::eval {

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;  // keys stay in insertion order: the same report, the same bytes

constexpr const char* kErrorDefinition =
    "Euclidean (L2) distance in mm between a predicted point and its ground truth, one sample per (rat, point, "
    "frame)";
constexpr const char* kPercentileDefinition =
    "linear interpolation between order statistics (numpy.percentile's default): for n errors sorted ascending "
    "e[0..n-1], P(q) = e[k] + (h - k) (e[k+1] - e[k]) with h = (n - 1) q, k = floor(h); median = P(0.5), "
    "p90 = P(0.9)";

Json stats_json(const Stats& s) {
  Json j;
  j["count"] = s.count;
  j["mean_mm"] = s.mean;
  j["median_mm"] = s.median;
  j["p90_mm"] = s.p90;
  j["min_mm"] = s.min;
  j["max_mm"] = s.max;
  return j;
}

std::string fixed2(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

// A name inside a Markdown table cell.
std::string cell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

std::string stats_cells(const Stats& s) {
  return std::to_string(s.count) + " | " + fixed2(s.mean) + " | " + fixed2(s.median) + " | " + fixed2(s.p90) + " | " +
         fixed2(s.max);
}

// Per-point rows: point name, count, each method's mean.
void point_rows(std::string& md, const Summary& s, const std::vector<size_t>& order) {
  md += "| point | n |";
  for (const auto& m : s.methods) md.append(" ").append(cell(m.name)).append(" |");
  md += "\n|---|---:|";
  for (size_t i = 0; i < s.methods.size(); ++i) md += "---:|";
  md += "\n";
  for (size_t p : order) {
    const auto& first = s.methods[0].per_point[p];
    md += "| " + cell(first.name) + " | " + std::to_string(first.stats.count) + " |";
    for (const auto& m : s.methods) md.append(" ").append(fixed2(m.per_point[p].stats.mean)).append(" |");
    md += "\n";
  }
}

// Writes `bytes` to `tmp`; false (and no file left) when that fails.
bool write_temporary(const fs::path& tmp, const std::string& bytes) {
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) return false;  // nothing was created (whatever stands at `tmp` is not ours to remove)
    os.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    os.flush();
    if (os) return true;
  }
  std::error_code ec;
  fs::remove(tmp, ec);
  return false;
}

}  // namespace

std::string report_json(const Evaluation& ev, const Summary& s, const Histogram& h) {
  Json j;
  j["format"] = "ratbody-eval-report";
  j["version"] = 1;
  j["title"] = ev.title;
  j["dataset"] = ev.dataset;
  j["split"] = ev.split;
  j["model"] = ev.model;
  j["date"] = ev.date;
  Json details = Json::object();
  for (const auto& [k, v] : ev.details) details[k] = v;
  j["details"] = details;
  j["units"] = "mm";
  j["definitions"] = {{"error", kErrorDefinition}, {"percentile", kPercentileDefinition}};
  j["num_frames"] = s.num_frames;
  j["rats"] = ev.rats();
  j["points"] = ev.points();
  Json methods = Json::array();
  for (const auto& m : s.methods) {
    Json jm;
    jm["name"] = m.name;
    jm["overall"] = stats_json(m.overall);
    Json per_rat = Json::object(), per_point = Json::object();
    for (const auto& g : m.per_rat) per_rat[g.name] = stats_json(g.stats);
    for (const auto& g : m.per_point) per_point[g.name] = stats_json(g.stats);
    jm["per_rat"] = per_rat;
    jm["per_point"] = per_point;
    Json ww;
    ww["rat"] = m.worst_window.rat;
    ww["first_frame"] = m.worst_window.first_frame;
    ww["last_frame"] = m.worst_window.last_frame;
    ww["frames"] = m.worst_window.frames;
    ww["mean_mm"] = m.worst_window.mean;
    jm["worst_window"] = ww;
    jm["on_first_method_worst_window_mm"] = m.on_first_worst_window;
    methods.push_back(jm);
  }
  j["methods"] = methods;
  j["window_frames"] = s.window_frames;
  Json other = Json::array();
  for (const auto& o : ev.other_frames) other.push_back({{"method", o.method}, {"frames", o.frames}, {"mean_mm", o.mean_mm}, {"count", o.count}});
  j["other_frames"] = other;
  Json hist;
  hist["file"] = kHistogramPng;
  hist["bin_width_mm"] = h.bin_width;
  hist["num_bins"] = h.num_bins;
  hist["upper_mm"] = h.upper();
  hist["last_bin_includes_errors_above_upper"] = true;
  Json fr = Json::object(), cn = Json::object();
  for (size_t m = 0; m < s.methods.size() && m < h.fraction.size(); ++m) {
    fr[s.methods[m].name] = h.fraction[m];
    cn[s.methods[m].name] = h.count[m];
  }
  hist["fraction"] = fr;
  hist["count"] = cn;
  j["histogram"] = hist;
  return j.dump(2) + "\n";
}

std::string report_markdown(const Evaluation& ev, const Summary& s, const ReportOptions& opt) {
  std::string md = "# " + ev.title + "\n\n";
  auto line = [&](const std::string& k, const std::string& v) {
    if (!v.empty()) md += "- **" + k + ":** " + v + "\n";
  };
  line("Dataset", ev.dataset);
  line("Split", ev.split);
  line("Model", ev.model);
  line("Date", ev.date);
  for (const auto& [k, v] : ev.details) line(k, v);
  const auto& first = s.methods[0];
  md += "- **Samples:** " + std::to_string(first.overall.count) + " per method (" +
        std::to_string(first.per_rat.size()) + " rats, " + std::to_string(first.per_point.size()) + " points, " +
        std::to_string(s.num_frames) + " frames counted per rat)\n";
  md += "\nErrors: " + std::string(kErrorDefinition) + ". Median and p90 (90th percentile): " +
        kPercentileDefinition + ". Every figure is in `" + kReportJson + "`.\n";

  md += "\n## Overall\n\n| method | n | mean (mm) | median (mm) | p90 (mm) | max (mm) |\n|---|---:|---:|---:|---:|---:|\n";
  for (const auto& m : s.methods) md += "| " + cell(m.name) + " | " + stats_cells(m.overall) + " |\n";

  const std::string W = std::to_string(s.window_frames);
  md += "\n## Worst " + W + "-frame window\n\nPer rat, every run of " + W + " consecutive scored frames; the mean over the "
        "run's samples. Each method's own worst run, and every method on " + cell(first.name) + "'s worst run (rat " +
        cell(first.worst_window.rat) + ", frames " + std::to_string(first.worst_window.first_frame) + "–" +
        std::to_string(first.worst_window.last_frame) + ").\n\n| method | its worst window: rat, frames | mean (mm) | on " +
        cell(first.name) + "'s worst window (mm) |\n|---|---|---:|---:|\n";
  for (const auto& m : s.methods)
    md += "| " + cell(m.name) + " | " + cell(m.worst_window.rat) + ", " + std::to_string(m.worst_window.first_frame) + "–" +
          std::to_string(m.worst_window.last_frame) + " | " + fixed2(m.worst_window.mean) + " | " + fixed2(m.on_first_worst_window) + " |\n";
  if (!ev.other_frames.empty()) {
    std::vector<std::string> sets, names;
    for (const auto& o : ev.other_frames) {
      if (std::find(sets.begin(), sets.end(), o.frames) == sets.end()) sets.push_back(o.frames);
      if (std::find(names.begin(), names.end(), o.method) == names.end()) names.push_back(o.method);
    }
    md += "\n## Other frames of the split (the train / validation gap)\n\nMean L2 error (mm).\n\n| method | test |";
    for (const auto& f : sets) md += " " + cell(f) + " |";
    md += "\n|---|---:|";
    for (size_t i = 0; i < sets.size(); ++i) md += "---:|";
    md += "\n";
    for (const auto& n : names) {
      std::string test = "–";
      for (const auto& m : s.methods)
        if (m.name == n) test = fixed2(m.overall.mean);
      md += "| " + cell(n) + " | " + test + " |";
      for (const auto& f : sets) {
        std::string v = "–";
        for (const auto& o : ev.other_frames)
          if (o.method == n && o.frames == f) v = fixed2(o.mean_mm) + " (n " + std::to_string(o.count) + ")";
        md += " " + v + " |";
      }
      md += "\n";
    }
  }

  md += "\n## Per rat\n\n| rat | method | n | mean (mm) | median (mm) | p90 (mm) | max (mm) |\n"
        "|---|---|---:|---:|---:|---:|---:|\n";
  for (size_t r = 0; r < first.per_rat.size(); ++r)
    for (const auto& m : s.methods)
      md += "| " + cell(m.per_rat[r].name) + " | " + cell(m.name) + " | " + stats_cells(m.per_rat[r].stats) + " |\n";

  // Points ranked by the first method's mean, worst first (ties keep the points' order).
  std::vector<size_t> order(first.per_point.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return first.per_point[a].stats.mean > first.per_point[b].stats.mean;
  });
  md += "\n## Per point\n\nMean L2 error (mm) of each method, points ranked by " + cell(first.name) + "'s mean.\n";
  const size_t k = std::max<size_t>(1, opt.md_point_rows);
  if (order.size() <= 2 * k) {
    md += "\n";
    point_rows(md, s, order);
  } else {
    md += "Only the " + std::to_string(k) + " worst and " + std::to_string(k) + " best of " +
          std::to_string(order.size()) + " points are listed; all are in `" + kReportJson + "`.\n\n### Worst " +
          std::to_string(k) + "\n\n";
    point_rows(md, s, std::vector<size_t>(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k)));
    md += "\n### Best " + std::to_string(k) + "\n\n";
    point_rows(md, s, std::vector<size_t>(order.end() - static_cast<std::ptrdiff_t>(k), order.end()));
  }

  md += "\n## Error histogram\n\nFraction of samples per L2-error bin, one colour per method; dashed lines at the "
        "means. [" + std::string(kHistogramPng) + "](" + kHistogramPng + ")\n\n![Error histogram](" + kHistogramPng +
        ")\n";
  return md;
}

Summary write_report(const std::string& dir, const Evaluation& ev, const ReportOptions& opt) {
  // Everything that can fail on the input fails here, before the disk is touched.
  const Summary s = summarize(ev);
  const Histogram h = make_histogram(ev);
  const std::vector<std::pair<std::string, std::string>> files = {
      {kReportJson, report_json(ev, s, h)},
      {kReportMarkdown, report_markdown(ev, s, opt)},
      {kHistogramPng, histogram_png(ev, s, h, opt)},
  };

  if (dir.empty()) throw InputError("report directory: empty path");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir))
    throw InputError("report directory " + dir + ": cannot create it" + (ec ? " (" + ec.message() + ")" : "") +
                     (fs::exists(dir) ? " (a file of that name exists)" : ""));

  std::vector<fs::path> tmps;
  auto drop_tmps = [&] {
    for (const auto& t : tmps) fs::remove(t, ec);
  };
  for (const auto& [name, bytes] : files) {
    const fs::path tmp = fs::path(dir) / (name + ".tmp");
    if (!write_temporary(tmp, bytes)) {
      drop_tmps();
      throw InputError("report directory " + dir + ": cannot write " + tmp.string() + " (permissions? disk full?)");
    }
    tmps.push_back(tmp);
  }
  for (size_t i = 0; i < files.size(); ++i) {
    const fs::path path = fs::path(dir) / files[i].first;
    fs::rename(tmps[i], path, ec);
    if (ec) {
      const std::string why = ec.message();
      for (size_t t = i; t < tmps.size(); ++t) fs::remove(tmps[t], ec);
      throw InputError("report directory " + dir + ": cannot rename " + tmps[i].string() + " to " + path.string() +
                       " (" + why + ")");
    }
  }
  return s;
}

}  // namespace ratbody::eval
