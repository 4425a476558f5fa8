// Evaluation reports: statistics against hand-computed values (odd and even counts, linear-interpolation
// percentiles), grouping per rat and per point, report.json parsed back, report.md's tables and folding,
// the histogram's bins and its PNG (size, not blank, each method's colour present), identical bytes on two
// runs, clear errors on bad input and no file or temporary left when anything fails.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "ratbody/error.hpp"
#include "ratbody/eval/report.hpp"
#include "support/files.hpp"

using namespace ratbody;
using namespace ratbody::eval;
using ratbody::test::error_of;
using ratbody::test::read_file;
using ratbody::test::temp_path;
namespace fs = std::filesystem;

namespace {

// Method A on two rats (r1 has nose and tail, r2 only nose) over frames 0 and 1; method B doubles every error
// and is added in another order.
//   A overall {1,2,3,6,10,20}: mean 7, median (3+6)/2 = 4.5, p90: h = 5·0.9 = 4.5 → 10 + 0.5·10 = 15
//   A r1 {1,2,3,6}: mean 3, median 2.5, p90: h = 2.7 → 3 + 0.7·3 = 5.1;  r2 {10,20}: 15, 15, 10 + 0.9·10 = 19
//   A nose {1,3,10,20}: mean 8.5, median 6.5, p90 10 + 0.7·10 = 17;  tail {2,6}: 4, 4, 2 + 0.9·4 = 5.6
Evaluation small() {
  Evaluation ev;
  ev.title = "Small evaluation";
  ev.dataset = "synthetic/small";
  ev.split = "test";
  ev.model = "model.safetensors";
  ev.date = "2026-12-16";
  ev.details = {{"Backend", "ref"}};
  ev.add("A", "r1", "nose", 0, 1.0);
  ev.add("A", "r1", "nose", 1, 3.0);
  ev.add("A", "r1", "tail", 0, 2.0);
  ev.add("A", "r1", "tail", 1, 6.0);
  ev.add("A", "r2", "nose", 0, 10.0);
  ev.add("A", "r2", "nose", 1, 20.0);
  ev.add("B", "r2", "nose", 1, 40.0);
  ev.add("B", "r1", "tail", 1, 12.0);
  ev.add("B", "r1", "nose", 0, 2.0);
  ev.add("B", "r2", "nose", 0, 20.0);
  ev.add("B", "r1", "tail", 0, 4.0);
  ev.add("B", "r1", "nose", 1, 6.0);
  return ev;
}

void expect_stats(const Stats& s, size_t n, double mean, double median, double p90, double mn, double mx) {
  EXPECT_EQ(s.count, n);
  EXPECT_NEAR(s.mean, mean, 1e-12);
  EXPECT_NEAR(s.median, median, 1e-12);
  EXPECT_NEAR(s.p90, p90, 1e-12);
  EXPECT_EQ(s.min, mn);
  EXPECT_EQ(s.max, mx);
}

// Three methods with spread-out errors over 3 rats × 25 points × 8 frames (deterministic, no RNG library).
Evaluation larger() {
  Evaluation ev;
  ev.title = "Larger evaluation";
  ev.dataset = "synthetic/larger";
  ev.split = "val";
  ev.model = "m.safetensors";
  ev.date = "2026-12-16";
  const char* methods[] = {"RatBodyFormer", "ARAP initial guess", "template fit (MAMMAL-style)"};
  const double scale[] = {6.0, 20.0, 14.0};
  for (int m = 0; m < 3; ++m) ev.add_method(methods[m]);
  for (int r = 0; r < 3; ++r)
    for (int p = 0; p < 25; ++p)
      for (int f = 0; f < 8; ++f)
        for (int m = 0; m < 3; ++m) {
          // A smooth pseudo-random spread in [0.2, 2.2) × scale; point p's mean grows with p.
          const double u = std::fmod(std::sin(1.7 * r + 0.37 * p + 2.3 * f + 0.9 * m) * 43758.5453, 1.0);
          ev.add(methods[m], "rat" + std::to_string(r), "bead" + std::to_string(p), 10 * f,
                 scale[m] * (0.2 + std::abs(u) + 0.04 * p));
        }
  return ev;
}

std::string fresh_dir(const std::string& name) {
  const std::string d = temp_path(name);
  fs::remove_all(d);
  return d;
}

size_t files_in(const std::string& dir) {
  if (!fs::exists(dir)) return 0;
  return static_cast<size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

}  // namespace

TEST(EvalStats, OddCount) {
  expect_stats(compute_stats({3, 1, 2, 5, 4}), 5, 3.0, 3.0, 4.6, 1.0, 5.0);  // p90: h = 3.6 → 4 + 0.6
}

TEST(EvalStats, EvenCount) {
  expect_stats(compute_stats({4, 1, 3, 2}), 4, 2.5, 2.5, 3.7, 1.0, 4.0);  // p90: h = 2.7 → 3 + 0.7
}

TEST(EvalStats, SingleValue) { expect_stats(compute_stats({7.25}), 1, 7.25, 7.25, 7.25, 7.25, 7.25); }

TEST(EvalStats, PercentileIsLinearInterpolation) {
  const std::vector<double> v = {10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110};  // n = 11: h = 10 q
  EXPECT_EQ(percentile(v, 0.0), 10);
  EXPECT_EQ(percentile(v, 1.0), 110);
  EXPECT_NEAR(percentile(v, 0.5), 60, 1e-12);
  EXPECT_NEAR(percentile(v, 0.9), 100, 1e-12);
  EXPECT_NEAR(percentile(v, 0.25), 35, 1e-12);  // h = 2.5
  EXPECT_NEAR(percentile(v, 0.99), 109, 1e-9);  // h = 9.9
  EXPECT_NE(error_of([&] { percentile(v, 1.5); }).find("outside [0, 1]"), std::string::npos);
  EXPECT_NE(error_of([] { percentile({}, 0.5); }).find("no values"), std::string::npos);
}

TEST(EvalStats, BadValues) {
  EXPECT_NE(error_of([] { compute_stats({}, "rat x"); }).find("rat x: no values"), std::string::npos);
  EXPECT_NE(error_of([] { compute_stats({1.0, std::nan("")}); }).find("value 1 is not finite"), std::string::npos);
}

TEST(EvalSummary, GroupsPerRatPerPointAndOverall) {
  const Evaluation ev = small();
  ASSERT_EQ(ev.methods(), (std::vector<std::string>{"A", "B"}));
  EXPECT_EQ(ev.rats(), (std::vector<std::string>{"r1", "r2"}));
  EXPECT_EQ(ev.points(), (std::vector<std::string>{"nose", "tail"}));
  const Summary s = summarize(ev);
  EXPECT_EQ(s.num_frames, 4u);
  ASSERT_EQ(s.methods.size(), 2u);
  for (int m = 0; m < 2; ++m) {
    const double k = m == 0 ? 1.0 : 2.0;  // B = 2 A
    const MethodSummary& ms = s.methods[m];
    EXPECT_EQ(ms.name, m == 0 ? "A" : "B");
    expect_stats(ms.overall, 6, 7 * k, 4.5 * k, 15 * k, 1 * k, 20 * k);
    ASSERT_EQ(ms.per_rat.size(), 2u);
    EXPECT_EQ(ms.per_rat[0].name, "r1");
    expect_stats(ms.per_rat[0].stats, 4, 3 * k, 2.5 * k, 5.1 * k, 1 * k, 6 * k);
    EXPECT_EQ(ms.per_rat[1].name, "r2");
    expect_stats(ms.per_rat[1].stats, 2, 15 * k, 15 * k, 19 * k, 10 * k, 20 * k);
    ASSERT_EQ(ms.per_point.size(), 2u);
    EXPECT_EQ(ms.per_point[0].name, "nose");
    expect_stats(ms.per_point[0].stats, 4, 8.5 * k, 6.5 * k, 17 * k, 1 * k, 20 * k);
    EXPECT_EQ(ms.per_point[1].name, "tail");
    expect_stats(ms.per_point[1].stats, 2, 4 * k, 4 * k, 5.6 * k, 2 * k, 6 * k);
  }
  EXPECT_EQ(summary_text(s),
            "A: mean 7.00 mm, median 4.50 mm, p90 15.00 mm (n = 6)\n"
            "B: mean 14.00 mm, median 9.00 mm, p90 30.00 mm (n = 6)\n");
  EXPECT_EQ(&s.method("B"), &s.methods[1]);
  EXPECT_NE(error_of([&] { s.method("C"); }).find("no method 'C'"), std::string::npos);
}

TEST(EvalHistogram, BinsAreNiceAndFractionsSumToOne) {
  Evaluation ev;
  // 100 errors 0.0, 0.3, …, 29.7 mm, plus one outlier at 1000 mm.
  for (int i = 0; i < 100; ++i) ev.add("M", "r", "p" + std::to_string(i), 0, 0.3 * i);
  ev.add("M", "r", "outlier", 0, 1000.0);
  const Histogram h = make_histogram(ev);
  // Upper bound from the 99th percentile: h = 100·0.99 = 99 → e[99] = 29.7; width = nice(29.7 / 30) = 1.
  EXPECT_EQ(h.bin_width, 1.0);
  EXPECT_EQ(h.num_bins, 30u);
  ASSERT_EQ(h.count.size(), 1u);
  EXPECT_EQ(h.count[0][0], 4u);   // 0, 0.3, 0.6, 0.9
  EXPECT_EQ(h.count[0][1], 3u);   // 1.2, 1.5, 1.8
  EXPECT_EQ(h.count[0][29], 4u);  // 29.1, 29.4, 29.7 and the outlier (the last bin holds the overflow)
  EXPECT_EQ(std::accumulate(h.count[0].begin(), h.count[0].end(), size_t{0}), 101u);
  EXPECT_NEAR(std::accumulate(h.fraction[0].begin(), h.fraction[0].end(), 0.0), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(h.fraction[0][0], 4.0 / 101.0);
}

TEST(EvalHistogram, AllZeroErrorsStillDraw) {
  Evaluation ev;
  ev.title = "Zero \u2014 errors";  // a non-ASCII title is drawn with '?' (the Hershey font is ASCII)
  for (int i = 0; i < 5; ++i) ev.add("M", "r", "p" + std::to_string(i), 0, 0.0);
  const Histogram h = make_histogram(ev);
  EXPECT_EQ(h.bin_width, 0.05);  // one millimetre of axis in about 30 bins
  EXPECT_EQ(h.num_bins, 20u);
  EXPECT_EQ(h.count[0][0], 5u);
  const std::string png = histogram_png(ev, summarize(ev), h);
  const cv::Mat img = cv::imdecode(std::vector<uchar>(png.begin(), png.end()), cv::IMREAD_COLOR);
  EXPECT_EQ(img.cols, ReportOptions{}.width);
  EXPECT_EQ(img.rows, ReportOptions{}.height);
}

TEST(EvalReport, JsonHoldsEveryFigure) {
  const std::string dir = fresh_dir("eval_json/nested");  // created with its parent
  const Evaluation ev = small();
  const Summary s = write_report(dir, ev);
  const auto j = nlohmann::ordered_json::parse(read_file(fs::path(dir) / "report.json"));
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"format", "version", "title", "dataset", "split", "model", "date",
                                            "details", "units", "definitions", "num_frames", "rats", "points",
                                            "methods", "window_frames", "other_frames", "histogram"}));
  EXPECT_EQ(j["title"], "Small evaluation");
  EXPECT_EQ(j["dataset"], "synthetic/small");
  EXPECT_EQ(j["split"], "test");
  EXPECT_EQ(j["model"], "model.safetensors");
  EXPECT_EQ(j["date"], "2026-12-16");
  EXPECT_EQ(j["details"]["Backend"], "ref");
  EXPECT_EQ(j["num_frames"], 4);
  EXPECT_NE(j["definitions"]["percentile"].get<std::string>().find("linear interpolation"), std::string::npos);
  ASSERT_EQ(j["methods"].size(), 2u);
  for (size_t m = 0; m < 2; ++m) {
    const auto& jm = j["methods"][m];
    const MethodSummary& ms = s.methods[m];
    EXPECT_EQ(jm["name"], ms.name);
    // Numbers read back to the same doubles.
    EXPECT_EQ(jm["overall"]["count"], ms.overall.count);
    EXPECT_EQ(jm["overall"]["mean_mm"].get<double>(), ms.overall.mean);
    EXPECT_EQ(jm["overall"]["median_mm"].get<double>(), ms.overall.median);
    EXPECT_EQ(jm["overall"]["p90_mm"].get<double>(), ms.overall.p90);
    for (const auto& g : ms.per_rat) {
      EXPECT_EQ(jm["per_rat"][g.name]["p90_mm"].get<double>(), g.stats.p90);
      EXPECT_EQ(jm["per_rat"][g.name]["count"], g.stats.count);
    }
    for (const auto& g : ms.per_point) EXPECT_EQ(jm["per_point"][g.name]["median_mm"].get<double>(), g.stats.median);
  }
  EXPECT_NEAR(j["methods"][0]["per_rat"]["r1"]["p90_mm"].get<double>(), 5.1, 1e-12);
  EXPECT_NEAR(j["methods"][1]["per_point"]["tail"]["p90_mm"].get<double>(), 11.2, 1e-12);
  const auto& jh = j["histogram"];
  EXPECT_EQ(jh["file"], "histogram.png");
  const auto fr = jh["fraction"]["B"].get<std::vector<double>>();
  EXPECT_EQ(fr.size(), jh["num_bins"].get<size_t>());
  EXPECT_NEAR(std::accumulate(fr.begin(), fr.end(), 0.0), 1.0, 1e-12);
  EXPECT_EQ(files_in(dir), 3u);  // report.json, report.md, histogram.png and no temporary
}

TEST(EvalReport, MarkdownForAPerson) {
  const std::string dir = fresh_dir("eval_md");
  write_report(dir, small());
  const std::string md = read_file(fs::path(dir) / "report.md");
  for (const char* want : {"# Small evaluation", "- **Dataset:** synthetic/small", "- **Split:** test",
                           "- **Model:** model.safetensors", "- **Date:** 2026-12-16", "- **Backend:** ref",
                           "6 per method (2 rats, 2 points, 4 frames counted per rat)", "linear interpolation",
                           "| A | 6 | 7.00 | 4.50 | 15.00 | 20.00 |", "| B | 6 | 14.00 | 9.00 | 30.00 | 40.00 |",
                           "| r1 | A | 4 | 3.00 | 2.50 | 5.10 | 6.00 |", "| r2 | B | 2 | 30.00 | 30.00 | 38.00 | 40.00 |",
                           "| nose | 4 | 8.50 | 17.00 |", "| tail | 2 | 4.00 | 8.00 |", "![Error histogram](histogram.png)"})
    EXPECT_NE(md.find(want), std::string::npos) << "missing: " << want << "\n" << md;
  EXPECT_LT(md.find("| nose |"), md.find("| tail |"));  // worst first
}

TEST(EvalReport, MarkdownFoldsManyPointsToWorstAndBest) {
  const std::string dir = fresh_dir("eval_fold");
  const Evaluation ev = larger();
  const Summary s = write_report(dir, ev);
  const std::string md = read_file(fs::path(dir) / "report.md");
  EXPECT_NE(md.find("### Worst 10"), std::string::npos);
  EXPECT_NE(md.find("### Best 10"), std::string::npos);
  EXPECT_NE(md.find("of 25 points"), std::string::npos);
  // The first method's worst and best points are listed, its median-ranked point is not.
  std::vector<GroupStats> pts = s.methods[0].per_point;
  std::stable_sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.stats.mean > b.stats.mean; });
  EXPECT_NE(md.find("| " + pts.front().name + " |"), std::string::npos);
  EXPECT_NE(md.find("| " + pts.back().name + " |"), std::string::npos);
  EXPECT_EQ(md.find("| " + pts[12].name + " |"), std::string::npos);
  size_t rows = 0;
  for (size_t at = md.find("| bead"); at != std::string::npos; at = md.find("| bead", at + 1)) ++rows;
  EXPECT_EQ(rows, 20u);
  const auto j = nlohmann::json::parse(read_file(fs::path(dir) / "report.json"));
  EXPECT_EQ(j["methods"][2]["per_point"].size(), 25u);  // the full table stays in the JSON
  EXPECT_EQ(j["methods"][2]["per_rat"].size(), 3u);
}

TEST(EvalReport, HistogramPng) {
  const std::string dir = fresh_dir("eval_png");
  ReportOptions opt;
  opt.width = 1000;
  opt.height = 600;
  write_report(dir, larger(), opt);
  const cv::Mat img = cv::imread((fs::path(dir) / "histogram.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 1000);
  EXPECT_EQ(img.rows, 600);
  size_t non_white = 0;
  std::vector<size_t> of_colour(3, 0);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      if (p != cv::Vec3b(255, 255, 255)) ++non_white;
      for (size_t m = 0; m < 3; ++m) {
        const auto c = method_colour(m);
        if (p == cv::Vec3b(c[2], c[1], c[0])) ++of_colour[m];
      }
    }
  EXPECT_GT(non_white, size_t(img.total() / 20));  // bars, axes and text, not a blank page
  for (size_t m = 0; m < 3; ++m) EXPECT_GT(of_colour[m], 500u) << "method " << m << "'s colour";
  EXPECT_NE(method_colour(0), method_colour(1));
  EXPECT_NE(method_colour(1), method_colour(2));
}

TEST(EvalReport, SameInputSameBytes) {
  const std::string a = fresh_dir("eval_same_a"), b = fresh_dir("eval_same_b");
  write_report(a, larger());
  write_report(b, larger());
  for (const char* f : {kReportJson, kReportMarkdown, kHistogramPng}) {
    const std::string x = read_file(fs::path(a) / f), y = read_file(fs::path(b) / f);
    EXPECT_FALSE(x.empty()) << f;
    EXPECT_EQ(x, y) << f;
  }
  // A second report into the same directory replaces the first whole.
  write_report(a, small());
  EXPECT_EQ(files_in(a), 3u);
  EXPECT_NE(read_file(fs::path(a) / kReportJson).find("Small evaluation"), std::string::npos);
}

TEST(EvalErrors, BadSamplesNameWhatIsWrong) {
  Evaluation ev;
  EXPECT_NE(error_of([&] { ev.add("A", "r1", "nose", 3, std::nan("")); }).find("method 'A', rat 'r1', point 'nose', frame 3: error is not finite"),
            std::string::npos);
  EXPECT_NE(error_of([&] { ev.add("A", "r1", "nose", 3, std::numeric_limits<double>::infinity()); })
                .find("not finite"),
            std::string::npos);
  EXPECT_NE(error_of([&] { ev.add("A", "r1", "nose", 3, -1.0); }).find("negative L2 error"), std::string::npos);
  EXPECT_NE(error_of([&] { ev.add("A", "r1", "nose", -1, 1.0); }).find("negative frame"), std::string::npos);
  EXPECT_NE(error_of([&] { ev.add("A", "", "nose", 0, 1.0); }).find("empty rat name"), std::string::npos);
  EXPECT_NE(error_of([&] { ev.add("A", "r1", "", 0, 1.0); }).find("empty point name"), std::string::npos);
  EXPECT_NE(error_of([&] { ev.add("", "r1", "nose", 0, 1.0); }).find("empty method name"), std::string::npos);
  EXPECT_NE(error_of([&] { ev.add("A", "r1", "no\nse", 0, 1.0); }).find("line break"), std::string::npos);
  EXPECT_TRUE(ev.methods().empty());  // a refused sample adds nothing, not even its method
}

TEST(EvalErrors, BadEvaluationsWriteNothing) {
  struct Case {
    const char* what;
    Evaluation ev;
    const char* message;
  };
  std::vector<Case> cases;
  cases.push_back({"no methods", Evaluation{}, "evaluation: no methods"});
  {
    Evaluation ev = small();
    ev.add_method("template fit");
    cases.push_back({"empty method", ev, "method 'template fit' has no samples"});
  }
  {
    Evaluation ev = small();
    ev.add("C", "r1", "nose", 0, 1.0);  // C lacks most of A's tags
    cases.push_back({"missing tags", ev, "method 'C' has no sample for rat 'r1', point 'nose', frame 1, which method 'A' has"});
  }
  {
    Evaluation ev = small();
    ev.add("B", "r2", "tail", 0, 1.0);  // a tag A does not have
    cases.push_back({"extra tag", ev, "method 'B' has a sample for rat 'r2', point 'tail', frame 0, which method 'A' lacks"});
  }
  {
    Evaluation ev = small();
    ev.add("A", "r2", "nose", 1, 5.0);
    cases.push_back({"duplicate", ev, "method 'A' has more than one sample for rat 'r2', point 'nose', frame 1"});
  }
  {
    Evaluation ev = small();
    ev.details.push_back({"Backend", "vk"});
    cases.push_back({"repeated detail", ev, "details key 'Backend' given twice"});
  }
  for (const auto& c : cases) {
    const std::string dir = fresh_dir(std::string("eval_bad_") + c.what);
    const std::string msg = error_of([&] { write_report(dir, c.ev); });
    EXPECT_NE(msg.find(c.message), std::string::npos) << c.what << ": " << msg;
    EXPECT_EQ(files_in(dir), 0u) << c.what;
  }
  ReportOptions tiny;
  tiny.width = 100;
  const std::string dir = fresh_dir("eval_bad_size");
  EXPECT_NE(error_of([&] { write_report(dir, small(), tiny); }).find("smaller than 480x320"), std::string::npos);
  EXPECT_EQ(files_in(dir), 0u);
}

TEST(EvalErrors, UnwritableDirectoryAndFailedWriteLeaveNoPartialFiles) {
  const std::string file = temp_path("eval_a_file");
  ratbody::test::write_text("eval_a_file", "x");
  EXPECT_NE(error_of([&] { write_report(file, small()); }).find("cannot create"), std::string::npos);
  EXPECT_NE(error_of([&] { write_report(file + "/sub", small()); }).find("cannot create"), std::string::npos);

  // The last temporary cannot be written (a directory stands in its way): the ones before it are removed and
  // no report file appears.
  const std::string dir = fresh_dir("eval_blocked");
  fs::create_directories(fs::path(dir) / "histogram.png.tmp");
  EXPECT_NE(error_of([&] { write_report(dir, small()); }).find("cannot write"), std::string::npos);
  EXPECT_EQ(files_in(dir), 1u);  // only the blocking directory
  EXPECT_FALSE(fs::exists(fs::path(dir) / "report.json"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "report.json.tmp"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "report.md.tmp"));

  // A rename that fails (report.md is a directory) leaves no temporary behind.
  const std::string dir2 = fresh_dir("eval_rename");
  fs::create_directories(fs::path(dir2) / "report.md" / "x");
  EXPECT_NE(error_of([&] { write_report(dir2, small()); }).find("cannot rename"), std::string::npos);
  for (const auto& e : fs::directory_iterator(dir2)) EXPECT_NE(e.path().extension(), ".tmp") << e.path();
  EXPECT_FALSE(fs::exists(fs::path(dir2) / "histogram.png"));
}

// Worst window: runs of consecutive scored frames per rat. A over 100 frames of r1 with error 1, except frames 60-69
// at 11; a 50-frame window holding all ten bad frames has mean (40·1 + 10·11)/50 = 3. B is 2 everywhere but
// frames 0-9 at 5: its own worst (5·10 + 2·40)/50 = 2.6, and on A's worst window 2 (frames 20-69 … any window
// holding 60-69 and not 0-9 is A's worst; the first such is 20-69).
TEST(EvalReport, WorstWindowAndOtherFrames) {
  Evaluation ev;
  for (int f = 0; f < 100; ++f) {
    ev.add("A", "r1", "p", f, f >= 60 && f < 70 ? 11.0 : 1.0);
    ev.add("B", "r1", "p", f, f < 10 ? 5.0 : 2.0);
  }
  ev.other_frames.push_back({"A", "training", 0.5, 200});
  ev.other_frames.push_back({"A", "validation", 1.5, 20});
  const Summary s = summarize(ev);
  EXPECT_EQ(s.window_frames, 50u);
  const auto& a = s.method("A").worst_window;
  EXPECT_DOUBLE_EQ(a.mean, 3.0);
  EXPECT_EQ(a.frames, 50u);
  EXPECT_EQ(a.first_frame, 20);
  EXPECT_EQ(a.last_frame, 69);
  EXPECT_DOUBLE_EQ(s.method("B").worst_window.mean, 2.6);
  EXPECT_EQ(s.method("B").worst_window.first_frame, 0);
  EXPECT_DOUBLE_EQ(s.method("B").on_first_worst_window, 2.0);
  EXPECT_DOUBLE_EQ(s.method("A").on_first_worst_window, 3.0);
  // A rat with fewer frames than the window: its one run is all of them.
  Evaluation few;
  for (int f = 0; f < 7; ++f) few.add("A", "r", "p", f, f);
  EXPECT_DOUBLE_EQ(summarize(few).method("A").worst_window.mean, 3.0);
  EXPECT_EQ(summarize(few).method("A").worst_window.frames, 7u);
  const std::string md = report_markdown(ev, s);
  EXPECT_NE(md.find("## Worst 50-frame window"), std::string::npos);
  EXPECT_NE(md.find("| A | r1, 20–69 | 3.00 | 3.00 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| A | 2.00 | 0.50 (n 200) | 1.50 (n 20) |"), std::string::npos) << md;
  const auto j = nlohmann::json::parse(report_json(ev, s, make_histogram(ev)));
  EXPECT_DOUBLE_EQ(j["methods"][1]["worst_window"]["mean_mm"].get<double>(), 2.6);
  EXPECT_DOUBLE_EQ(j["other_frames"][1]["mean_mm"].get<double>(), 1.5);
  ev.other_frames.push_back({"A", "", 1, 1});
  EXPECT_THROW(summarize(ev), InputError);
}

TEST(EvalStats, SpearmanRankCorrelation) {
  EXPECT_DOUBLE_EQ(spearman({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0);
  EXPECT_DOUBLE_EQ(spearman({1, 2, 3, 4}, {1, 4, 9, 16}), 1.0);  // any increasing map
  EXPECT_DOUBLE_EQ(spearman({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0);
  // Ranks x 1,2,3,4,5 and y 2,1,4,3,5: Σd² = 4, ρ = 1 − 6·4 / (5·24) = 0.8.
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {2, 1, 4, 3, 5}), 0.8, 1e-12);
  // Ties take their mean rank: x ranks 1.5,1.5,3; y 1,2,3 → Pearson of (−.5,−.5,1) and (−1,0,1) = 1.5/√(1.5·2).
  EXPECT_NEAR(spearman({7, 7, 9}, {1, 2, 3}), 1.5 / std::sqrt(3.0), 1e-12);
  EXPECT_EQ(spearman({1}, {2}), 0.0);
  EXPECT_EQ(spearman({1, 1, 1}, {1, 2, 3}), 0.0);
  EXPECT_THROW(spearman({1, 2}, {1}), InputError);
}
