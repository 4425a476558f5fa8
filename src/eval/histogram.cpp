// The error histogram: common bins for all methods and its picture (bars side by side per bin, a dashed line
// at each method's mean, legend, ticks, labels), drawn with OpenCV and encoded as PNG.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ratbody/error.hpp"
#include "ratbody/eval/report.hpp"

namespace ratbody::eval {

namespace {

constexpr size_t kTargetBins = 30;

// The smallest of {1, 2, 2.5, 5} × 10^k that is ≥ x (x > 0).
double nice_step(double x) {
  const double base = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * base >= x * (1.0 - 1e-12)) return m * base;
  return 10.0 * base;
}

// Fewest decimals that print `step` (and its multiples) exactly.
int decimals_for(double step) {
  for (int d = 0; d < 6; ++d) {
    const double scaled = step * std::pow(10.0, d);
    if (std::abs(scaled - std::round(scaled)) < 1e-6 * std::max(1.0, scaled)) return d;
  }
  return 6;
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

cv::Scalar bgr(size_t method) {
  const auto c = method_colour(method);
  return cv::Scalar(c[2], c[1], c[0]);
}

const cv::Scalar kInk(40, 40, 40), kGrid(228, 228, 228), kWhite(255, 255, 255), kFrame(160, 160, 160);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

cv::Size text_size(const std::string& s, double scale, int* baseline = nullptr) {
  int b = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, scale, 1, &b);
  if (baseline) *baseline = b;
  return sz;
}

// The Hershey fonts have ASCII only: each other UTF-8 character becomes one '?'.
std::string ascii(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c < 0x80) out += static_cast<char>(c);
    else if (c >= 0xC0) out += '?';  // a lead byte; continuation bytes (0x80–0xBF) are dropped
  }
  return out;
}

// Text with its baseline at (x, y); align: 0 left, 1 centre, 2 right.
void text(cv::Mat& img, const std::string& utf8, int x, int y, double scale, const cv::Scalar& c, int align = 0) {
  const std::string s = ascii(utf8);
  const int w = text_size(s, scale).width;
  cv::putText(img, s, cv::Point(x - (align == 1 ? w / 2 : align == 2 ? w : 0), y), kFont, scale, c, 1, cv::LINE_AA);
}

void dashed_vline(cv::Mat& img, int x, int y_top, int y_bottom, const cv::Scalar& c) {
  for (int y = y_top; y < y_bottom; y += 12)
    cv::line(img, cv::Point(x, y), cv::Point(x, std::min(y + 7, y_bottom)), c, 2, cv::LINE_8);
}

}  // namespace

std::array<uint8_t, 3> method_colour(size_t i) {
  // Matplotlib's "tab10" without its grey and olive (grey is the grid's, olive reads as a dull green).
  static constexpr std::array<std::array<uint8_t, 3>, 8> palette{{{31, 119, 180},
                                                                   {255, 127, 14},
                                                                   {44, 160, 44},
                                                                   {214, 39, 40},
                                                                   {148, 103, 189},
                                                                   {140, 86, 75},
                                                                   {227, 119, 194},
                                                                   {23, 190, 207}}};
  return palette[i % palette.size()];
}

Histogram make_histogram(const Evaluation& ev) {
  if (ev.methods().empty()) throw InputError("evaluation: no methods");
  std::vector<std::vector<double>> sorted(ev.methods().size());
  double upper_raw = 0.0;
  for (size_t m = 0; m < sorted.size(); ++m) {
    if (ev.samples(m).empty()) throw InputError("evaluation: method '" + ev.methods()[m] + "' has no samples");
    for (const auto& s : ev.samples(m)) sorted[m].push_back(s.error_mm);
    std::sort(sorted[m].begin(), sorted[m].end());
    upper_raw = std::max(upper_raw, percentile(sorted[m], 0.99));
  }
  if (!(upper_raw > 0.0)) upper_raw = 1.0;  // all errors zero: still draw one millimetre of axis

  Histogram h;
  h.bin_width = nice_step(upper_raw / static_cast<double>(kTargetBins));
  h.num_bins = std::max<size_t>(1, static_cast<size_t>(std::ceil(upper_raw / h.bin_width - 1e-9)));
  for (const auto& v : sorted) {
    std::vector<size_t> count(h.num_bins, 0);
    for (double e : v) count[std::min(h.num_bins - 1, static_cast<size_t>(e / h.bin_width))]++;
    std::vector<double> fraction(h.num_bins);
    for (size_t b = 0; b < h.num_bins; ++b) fraction[b] = static_cast<double>(count[b]) / static_cast<double>(v.size());
    h.count.push_back(std::move(count));
    h.fraction.push_back(std::move(fraction));
  }
  return h;
}

std::string histogram_png(const Evaluation& ev, const Summary& s, const Histogram& h, const ReportOptions& opt) {
  if (opt.width < 480 || opt.height < 320)
    throw InputError("histogram size " + std::to_string(opt.width) + "x" + std::to_string(opt.height) +
                     " is smaller than 480x320");
  const size_t nm = s.methods.size();
  if (nm == 0 || h.fraction.size() != nm || h.num_bins == 0 || !(h.bin_width > 0.0))
    throw InputError("histogram: does not match the summary (" + std::to_string(h.fraction.size()) + " methods, " +
                     std::to_string(nm) + " in the summary)");

  cv::Mat img(opt.height, opt.width, CV_8UC3, kWhite);
  const int x0 = 84, x1 = opt.width - 24, y0 = 48, y1 = opt.height - 66;
  const double upper = h.upper();
  auto px = [&](double mm) { return x0 + static_cast<int>(std::lround(mm / upper * (x1 - x0))); };

  double fmax = 0.0;
  for (const auto& f : h.fraction) fmax = std::max(fmax, *std::max_element(f.begin(), f.end()));
  // Headroom above the tallest bar for the legend and the mean labels.
  const double ystep = nice_step(std::max(fmax, 1e-3) * 1.3 / 5.0);
  const double ymax = std::ceil(std::max(fmax, 1e-3) * 1.3 / ystep - 1e-9) * ystep;
  auto py = [&](double f) { return y1 - static_cast<int>(std::lround(f / ymax * (y1 - y0))); };

  // Grid and y ticks.
  const int ydec = decimals_for(ystep);
  for (int k = 0; k * ystep <= ymax * (1 + 1e-9); ++k) {
    const int y = py(k * ystep);
    if (k > 0) cv::line(img, cv::Point(x0 + 1, y), cv::Point(x1, y), kGrid, 1, cv::LINE_8);
    cv::line(img, cv::Point(x0 - 5, y), cv::Point(x0, y), kInk, 1, cv::LINE_8);
    text(img, fixed(k * ystep, ydec), x0 - 8, y + 5, 0.45, kInk, 2);
  }

  // Bars: each bin split into one slot per method.
  for (size_t b = 0; b < h.num_bins; ++b) {
    const int bl = px(static_cast<double>(b) * h.bin_width), br = px(static_cast<double>(b + 1) * h.bin_width);
    const double gap = std::floor((br - bl) * 0.1);
    const double slot = (br - bl - 2 * gap) / static_cast<double>(nm);
    for (size_t m = 0; m < nm; ++m) {
      const double f = h.fraction[m][b];
      if (f <= 0.0) continue;
      const int l = bl + static_cast<int>(std::lround(gap + m * slot));
      const int r = std::max(l, bl + static_cast<int>(std::lround(gap + (m + 1) * slot)) - 1);
      const int top = std::min(py(f), y1 - 1);  // a non-empty bin shows at least one pixel
      cv::rectangle(img, cv::Point(l, top), cv::Point(r, y1 - 1), bgr(m), cv::FILLED, cv::LINE_8);
    }
  }

  // Axes and x ticks.
  cv::line(img, cv::Point(x0, y0), cv::Point(x0, y1), kInk, 1, cv::LINE_8);
  cv::line(img, cv::Point(x0, y1), cv::Point(x1, y1), kInk, 1, cv::LINE_8);
  const double xstep = std::max(h.bin_width, nice_step(upper / 10.0));
  const int xdec = decimals_for(xstep);
  for (int k = 0; k * xstep <= upper * (1 + 1e-9); ++k) {
    const int x = px(k * xstep);
    cv::line(img, cv::Point(x, y1), cv::Point(x, y1 + 5), kInk, 1, cv::LINE_8);
    text(img, fixed(k * xstep, xdec), x, y1 + 20, 0.45, kInk, 1);
  }
  text(img, "L2 error (mm)", (x0 + x1) / 2, opt.height - 16, 0.55, kInk, 1);
  bool overflow = false;
  for (size_t m = 0; m < nm; ++m) overflow = overflow || s.methods[m].overall.max >= upper;
  if (overflow) text(img, "last bin includes errors >= " + fixed(upper, xdec) + " mm", x1, opt.height - 16, 0.4, kInk, 2);
  {
    // Rotated y label: drawn upright on its own canvas, then turned a quarter left.
    const std::string label = "fraction of samples";
    int base = 0;
    const cv::Size sz = text_size(label, 0.55, &base);
    cv::Mat canvas(sz.height + base + 4, sz.width + 4, CV_8UC3, kWhite), turned;
    cv::putText(canvas, label, cv::Point(2, sz.height + 2), kFont, 0.55, kInk, 1, cv::LINE_AA);
    cv::rotate(canvas, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int ty = std::max(0, (y0 + y1) / 2 - turned.rows / 2);
    if (ty + turned.rows <= img.rows && 10 + turned.cols <= img.cols)
      turned.copyTo(img(cv::Rect(10, ty, turned.cols, turned.rows)));
  }

  // Legend box, top right inside the plot (placed first so that the mean labels can keep out of it).
  std::vector<std::string> entries;
  int tw = 0;
  for (size_t m = 0; m < nm; ++m) {
    entries.push_back(s.methods[m].name + " (mean " + fixed(s.methods[m].overall.mean, 2) + " mm)");
    tw = std::max(tw, text_size(ascii(entries.back()), 0.5).width);
  }
  const int row = 22, lw = std::min(tw + 48, x1 - x0 - 20), lh = row * static_cast<int>(nm) + 12;
  const cv::Rect legend(x1 - lw - 10, y0 + 10, lw, lh);

  // Mean lines and their values (staggered so that close means stay readable; below the legend where a label
  // would fall on it).
  for (size_t m = 0; m < nm; ++m) {
    const double mean = s.methods[m].overall.mean;
    const int x = std::clamp(px(mean), x0 + 1, x1 - 1);
    dashed_vline(img, x, y0, y1, bgr(m));
    const std::string label = fixed(mean, 2) + " mm";
    const int w = text_size(label, 0.45).width;
    const bool left = x + 6 + w > x1;
    const int lx = left ? x - 6 - w : x + 6;
    int ly = y0 + 16 + 18 * static_cast<int>(m);
    if ((cv::Rect(lx, ly - 12, w, 16) & legend).area() > 0) ly = legend.br().y + 18 + 18 * static_cast<int>(m);
    text(img, label, lx, ly, 0.45, bgr(m));
  }

  cv::rectangle(img, legend, kWhite, cv::FILLED, cv::LINE_8);
  cv::rectangle(img, legend, kFrame, 1, cv::LINE_8);
  for (size_t m = 0; m < nm; ++m) {
    const int ry = legend.y + 8 + row * static_cast<int>(m);
    cv::rectangle(img, cv::Point(legend.x + 10, ry + 3), cv::Point(legend.x + 34, ry + 15), bgr(m), cv::FILLED,
                  cv::LINE_8);
    text(img, entries[m], legend.x + 42, ry + 14, 0.5, kInk);
  }

  text(img, ev.title, opt.width / 2, 30, 0.7, kInk, 1);

  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png, {cv::IMWRITE_PNG_COMPRESSION, 6}))
    throw std::runtime_error("histogram: OpenCV could not encode the PNG");  // not the input's fault
  return std::string(png.begin(), png.end());
}

}  // namespace ratbody::eval
