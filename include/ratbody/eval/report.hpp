// Evaluation reports: error statistics per method, per rat, per point and overall; report.json, report.md and
// an error histogram PNG like the paper's figures, all written into one directory.
//
// Input. One Evaluation holds several methods (the model under test first, then its baselines, e.g.
// "RatBodyFormer", "ARAP initial guess", "template fit (MAMMAL-style)"). Each method has samples
//     e = ‖x̂ − x‖₂   (mm)  for one (rat, point, frame),
// the Euclidean distance between a predicted point x̂ and its ground truth x. Every method must have exactly
// the same set of (rat, point, frame) tags (the same samples, so the figures compare like with like), each
// tag once. Points are grouped by name across rats: give different points different names.
//
// Statistics of a group of n errors, sorted ascending e₍₀₎ ≤ … ≤ e₍ₙ₋₁₎:
//     mean        = (1/n) Σᵢ eᵢ                       (summed in ascending order, so the order of add() is moot)
//     percentile q ∈ [0, 1]: h = (n − 1)·q, k = ⌊h⌋,
//                 P(q) = e₍ₖ₎ + (h − k)·(e₍ₖ₊₁₎ − e₍ₖ₎)   (linear interpolation between order statistics:
//                                                     numpy.percentile's default, "linear"; P(q) = e₍ₖ₎ at k = n−1)
//     median      = P(0.5)    (the middle value for odd n, the mean of the two middle values for even n)
//     p90         = P(0.9)
//     min, max    = e₍₀₎, e₍ₙ₋₁₎
// Groups: overall (all samples of the method), per rat (all its points and frames), per point (all rats and
// frames that have it).
//
// Worst window. Per rat, its scored frames in ascending order; every run of `window_frames` (50) consecutive ones
// (all of them when the rat has fewer); a method's mean over the samples of a run. A method's worst window is its
// largest such mean; every method's mean on the first method's worst window (the same frames) is given too, so a
// table can say how the baselines do where the model does worst.
//
// Other frames. Errors on other frames of the split (its training and validation frames, say), given by the caller
// per method and set (SetError), are shown beside the test figures as the train / validation gap.
//
// Histogram. Common bins for all methods: width w = a "nice" step (1, 2, 2.5 or 5 × 10ᵏ mm) giving about 30
// bins up to U = the largest per-method 99th percentile, rounded up to a multiple of w; bin b holds
// b·w ≤ e < (b+1)·w, and the last bin also holds every error ≥ U (so nothing is dropped). The bar height is
// the fraction of that method's samples in the bin (each method's bars sum to 1). Bars of the methods stand
// side by side within a bin, each method in its own colour (method_colour); a dashed vertical line in that
// colour marks each method's mean, labelled with its value.
//
// Output files (the directory is created if missing). All three are rendered in memory before the disk is
// touched, so bad input writes nothing; each is then written to NAME.tmp and renamed onto NAME, so a file is
// there whole or not at all, and a failed write removes the temporaries (an existing NAME stays as it was):
//     report.json     every figure: header, definitions, per-method overall / per-rat / per-point statistics,
//                     histogram bins and fractions; keys in a fixed order, every number printed so
//                     that it reads back to the same double
//     report.md       for a person: what was evaluated, an overall table and a per-rat table comparing the
//                     methods, a per-point table (the worst and best `md_point_rows` points by the first
//                     method's mean when there are more than twice that many), a link to the histogram
//     histogram.png   the histogram above; same input → same bytes
//
// Usage (from `ratbody eval`):
//     ratbody::eval::Evaluation ev;
//     ev.title = "RatBodyFormer on the test split";
//     ev.dataset = data_dir; ev.split = "test"; ev.model = model_path; ev.date = "2026-12-16";
//     for (const auto& m : {"RatBodyFormer", "ARAP initial guess"}) ev.add_method(m);  // fixes the order
//     for (...each sample...) ev.add("RatBodyFormer", rat, point, frame, err_mm);
//     const ratbody::eval::Summary s = ratbody::eval::write_report(out_dir, ev);
//     std::fputs(ratbody::eval::summary_text(s).c_str(), stdout);
//     double mean = s.method("RatBodyFormer").overall.mean;
//
// Every failure is an InputError naming what is wrong (no methods, a method without samples, a non-finite or
// negative error, an empty name, tags that differ between methods, a duplicate tag, an empty or repeated
// details key, an unwritable directory).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace ratbody::eval {

// Statistics of one group of errors (mm); see the definitions above.
struct Stats {
  size_t count = 0;
  double mean = 0.0, median = 0.0, p90 = 0.0, min = 0.0, max = 0.0;
};

// P(q) of ascending `sorted` (non-empty, q in [0, 1]) by linear interpolation, as defined above.
double percentile(const std::vector<double>& sorted, double q);
// Spearman's rank correlation of x and y (same length): the Pearson correlation of their ranks, ties given their
// mean rank; 0 when fewer than 2 values or either has no spread. InputError when the lengths differ.
double spearman(const std::vector<double>& x, const std::vector<double>& y);
// Statistics of `values` (any order; non-empty and finite, else InputError naming `what`).
Stats compute_stats(std::vector<double> values, const std::string& what = "errors");

// One evaluation: its header (what was evaluated, for the report) and each method's tagged errors.
class Evaluation {
 public:
  std::string title = "Evaluation";  // the report's heading
  std::string dataset;               // dataset name or directory
  std::string split;                 // e.g. "test"
  std::string model;                 // model file evaluated
  std::string date;                  // supplied by the caller (not read from the clock: same input, same bytes)
  std::vector<std::pair<std::string, std::string>> details;  // further header lines, in order (e.g. backend)
  size_t window_frames = 50;  // the worst window's length in scored frames (>= 1)
  // Mean error of a method on other frames of the split ("training", "validation"); see "Other frames".
  struct SetError {
    std::string method, frames;
    double mean_mm = 0;
    size_t count = 0;  // samples
  };
  std::vector<SetError> other_frames;

  // Declares a method (no-op if present); methods keep the order of their first declaration or add().
  void add_method(const std::string& method);
  // One sample: the L2 error of `point` of `rat` in `frame` under `method` (declared here when new).
  // InputError when error_mm is NaN, infinite or negative, a name is empty or has a line break, or frame < 0.
  void add(const std::string& method, const std::string& rat, const std::string& point, int64_t frame,
           double error_mm);

  struct Sample {
    uint32_t rat, point;  // indices into rats() and points()
    int64_t frame;
    double error_mm;
  };
  const std::vector<std::string>& methods() const { return methods_; }
  const std::vector<std::string>& rats() const { return rats_; }      // order of first appearance
  const std::vector<std::string>& points() const { return points_; }  // order of first appearance
  const std::vector<Sample>& samples(size_t method) const { return samples_[method]; }

 private:
  static uint32_t intern(std::vector<std::string>& names, std::unordered_map<std::string, uint32_t>& index,
                         const std::string& name);
  std::vector<std::string> methods_, rats_, points_;
  std::unordered_map<std::string, uint32_t> method_index_, rat_index_, point_index_;
  std::vector<std::vector<Sample>> samples_;
};

struct GroupStats {
  std::string name;  // the rat's or the point's name
  Stats stats;
};

// A run of consecutive scored frames of one rat and a method's mean error over it.
struct Window {
  std::string rat;
  int64_t first_frame = 0, last_frame = 0;
  size_t frames = 0;
  double mean = 0;
};

struct MethodSummary {
  std::string name;
  Stats overall;
  Window worst_window;               // this method's worst window
  double on_first_worst_window = 0;  // this method's mean on the first method's worst window
  std::vector<GroupStats> per_rat;    // in Evaluation::rats() order, rats this method has samples of
  std::vector<GroupStats> per_point;  // in Evaluation::points() order, points this method has samples of
};

struct Summary {
  std::vector<MethodSummary> methods;  // in Evaluation::methods() order
  size_t num_frames = 0;               // distinct (rat, frame) pairs evaluated, per method
  size_t window_frames = 50;           // Evaluation::window_frames
  // The method called `name` (InputError when there is none).
  const MethodSummary& method(const std::string& name) const;
};

// Checks the evaluation (see "Every failure" above) and computes every statistic.
Summary summarize(const Evaluation& ev);

// One line per method for a terminal, e.g.
//   "RatBodyFormer: mean 6.52 mm, median 5.90 mm, p90 11.30 mm (n = 15700)\n"
std::string summary_text(const Summary& s);

struct Histogram {
  double bin_width = 0.0;                    // mm
  size_t num_bins = 0;                       // bins [b·w, (b+1)·w); the last also holds errors ≥ num_bins·w
  std::vector<std::vector<double>> fraction;  // [method][bin], each row sums to 1
  std::vector<std::vector<size_t>> count;     // [method][bin]
  double upper() const { return bin_width * static_cast<double>(num_bins); }
};

// The histogram of a checked evaluation (see "Histogram" above).
Histogram make_histogram(const Evaluation& ev);

// The colour of the i-th method in the histogram, RGB (a fixed palette of 8, repeating).
std::array<uint8_t, 3> method_colour(size_t i);

struct ReportOptions {
  int width = 1200, height = 720;  // histogram.png size in pixels (at least 480 × 320)
  size_t md_point_rows = 10;       // report.md lists all points when ≤ 2× this many, else the worst and best
};

// The histogram as PNG bytes (deterministic).
std::string histogram_png(const Evaluation& ev, const Summary& s, const Histogram& h, const ReportOptions& opt = {});
// report.json / report.md as text.
std::string report_json(const Evaluation& ev, const Summary& s, const Histogram& h);
std::string report_markdown(const Evaluation& ev, const Summary& s, const ReportOptions& opt = {});

// File names inside the report directory.
inline constexpr const char* kReportJson = "report.json";
inline constexpr const char* kReportMarkdown = "report.md";
inline constexpr const char* kHistogramPng = "histogram.png";

// Checks, summarises and writes report.json, report.md and histogram.png into `dir` (created if missing).
Summary write_report(const std::string& dir, const Evaluation& ev, const ReportOptions& opt = {});

}  // namespace ratbody::eval
