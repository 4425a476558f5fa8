// Anipose pose-3d CSV and DeepLabCut 3D CSV.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "io/io_util.hpp"
#include "io/keypoint_readers.hpp"

namespace ratbody::io::detail {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// A coordinate or score field: a number, or empty / "nan" (pandas writes NaN as an empty field). Infinity
// ("inf", "-inf": a division by zero upstream) is missing too, as the HDF5 and MAT readers take it.
double number_or_nan(const std::string& path, const std::string& s, size_t line, size_t col, const std::string& header) {
  if (s.empty() || is_nan_text(s) || is_inf_text(s)) return std::numeric_limits<double>::quiet_NaN();
  double v;
  if (!parse_double(s, v)) fail(path, where_csv(line, col, header), "expected a number or an empty field, got '" + s + "'");
  return v;
}

int frame_number(const std::string& path, const std::string& s, size_t line, size_t col, const std::string& header) {
  long v = -1;
  double d;
  if (!parse_int(s, v)) {
    // pandas writes an integer column that once held NaN as floats ("12.0").
    if (!parse_double(s, d) || d != std::floor(d) || std::fabs(d) > 2e9)
      fail(path, where_csv(line, col, header), "expected an integer frame number, got '" + s + "'");
    v = static_cast<long>(d);
  }
  if (v < 0 || v > std::numeric_limits<int>::max())
    fail(path, where_csv(line, col, header), "frame number " + s + " out of range (expected >= 0)");
  return static_cast<int>(v);
}

void check_fields(const std::string& path, const std::vector<std::string>& fields, size_t expected, size_t line) {
  if (fields.size() != expected)
    fail(path, where_csv(line, 0), "has " + std::to_string(fields.size()) + " fields, expected " +
                                       std::to_string(expected) + " as in the header (truncated or garbled line?)");
}

}  // namespace

// Anipose's triangulate writes, per body part, {bp}_x, _y, _z, _error, _ncams, _score; then M_00..M_22 and
// center_0..2 (the axes alignment it applied) and fnum. Points it could not triangulate are empty (NaN).
namespace {
class AniposeRows final : public CsvKeypointRows {
 public:
  AniposeRows(const std::string& path, const KeypointReadOptions& o) : path(path), o(o), lines(path) {
  std::string first;
  if (!lines.next(first) || first.empty()) fail(path, "line 1", "empty file, expected the Anipose header (*_x, *_y, *_z, ..., fnum)");
  header = split_commas(first);
  for (size_t c = 0; c < header.size(); ++c) {
    const std::string& h = header[c];
    if (h == "fnum") {
      if (fnum >= 0) fail(path, where_csv(1, c + 1, h), "repeated column");
      fnum = static_cast<int>(c);
      continue;
    }
    if ((h.size() == 4 && h.rfind("M_", 0) == 0 && h[2] >= '0' && h[2] <= '2' && h[3] >= '0' && h[3] <= '2') ||
        (h.size() == 8 && h.rfind("center_", 0) == 0 && h[7] >= '0' && h[7] <= '2'))
      continue;  // the alignment anipose applied; the coordinates are already in its frame
    bool matched = false;
    for (int s = 0; s < 6 && !matched; ++s) {
      const std::string suf = suffixes[s];
      if (h.size() > suf.size() && h.ends_with(suf)) {
        const std::string bp = h.substr(0, h.size() - suf.size());
        auto [it, fresh] = cols.try_emplace(bp);
        if (fresh) {
          it->second.fill(-1);
          parts.push_back(bp);
        }
        if (it->second[s] >= 0) fail(path, where_csv(1, c + 1, h), "repeated column");
        it->second[s] = static_cast<int>(c);
        matched = true;
      }
    }
    if (!matched)
      fail(path, where_csv(1, c + 1, h), "unexpected column '" + h +
                                             "' (expected {bodypart}_x/_y/_z/_error/_ncams/_score, M_ij, center_i, fnum)");
  }
  if (fnum < 0) fail(path, "line 1", "no fnum column (not an Anipose pose-3d file?)");
  if (parts.empty()) fail(path, "line 1", "no body part columns ({bodypart}_x, _y, _z)");
  for (const auto& bp : parts)
    for (int s = 0; s < 3; ++s)
      if (cols[bp][s] < 0) fail(path, "line 1", "body part '" + bp + "' has no " + suffixes[s] + " column");
  names_ = parts;
  }

  bool next(KeypointTrack& t) override {
    const size_t K = parts.size();
    std::string line;
    if (!lines.next(line)) return false;
    const size_t ln = lines.line_number();
    if (line.empty()) {
      if (!lines.next(line)) return false;  // the final line break
      fail(path, where_csv(ln, 0), "empty line");
    }
    const auto fields = split_commas(line);
    check_fields(path, fields, header.size(), ln);
    t.frames.push_back(frame_number(path, fields[fnum], ln, fnum + 1, "fnum"));
    for (size_t k = 0; k < K; ++k) {
      const auto& c = cols[parts[k]];
      float p[3];
      bool ok = true;
      for (int a = 0; a < 3; ++a) {
        const double v = number_or_nan(path, fields[c[a]], ln, c[a] + 1, header[c[a]]);
        p[a] = static_cast<float>(v);
        ok = ok && fits_float(v);
      }
      for (int s = 3; s < 6; ++s)
        if (c[s] >= 0) number_or_nan(path, fields[c[s]], ln, c[s] + 1, header[c[s]]);  // checked, not used
      if (c[5] >= 0 && o.min_score > 0) {
        const double score = number_or_nan(path, fields[c[5]], ln, c[5] + 1, header[c[5]]);
        if (std::isnan(score) || score < o.min_score) ok = false;
      }
      for (int a = 0; a < 3; ++a) t.xyz.push_back(ok ? p[a] : kNaN);
      t.observed.push_back(ok ? 1 : 0);
    }
    return true;
  }

 private:
  static constexpr const char* suffixes[] = {"_x", "_y", "_z", "_error", "_ncams", "_score"};
  std::string path;
  KeypointReadOptions o;
  LineReader lines;
  std::vector<std::string> header;
  std::vector<std::string> parts;                  // in order of first column
  std::map<std::string, std::array<int, 6>> cols;  // part -> column per suffix
  int fnum = -1;
};
}  // namespace

std::unique_ptr<CsvKeypointRows> open_anipose_csv(const std::string& path, const KeypointReadOptions& o) {
  return std::make_unique<AniposeRows>(path, o);
}

KeypointTrack read_anipose_csv(const std::string& path, const KeypointReadOptions& o) {
  const auto rows = open_anipose_csv(path, o);
  KeypointTrack t;
  t.keypoint_names = rows->names();
  while (rows->next(t)) {
  }
  return t;
}

// DeepLabCut writes its pandas frame with a column MultiIndex: a row per level (scorer, [individuals,]
// bodyparts, coords), the level name in the first field; then one row per frame, the index first.
// 3D (triangulate) coords are x, y, z; a likelihood column, where present, is the score.
namespace {
class DlcRows final : public CsvKeypointRows {
 public:
  DlcRows(const std::string& path, const KeypointReadOptions& o) : path(path), lines(path) {
  std::string text;
  if (!lines.next(text) || text.empty()) fail(path, "line 1", "empty file, expected DeepLabCut's header rows (scorer, bodyparts, coords)");
  lines.back();
  size_t row = 0;
  auto header_row = [&](const char* name, bool optional) -> std::vector<std::string> {
    if (!lines.next(text)) fail(path, where_csv(row + 1, 0), std::string("file ends before the '") + name + "' header row");
    auto f = split_commas(text);
    if (f[0] != name) {
      if (optional) {
        lines.back();
        return {};
      }
      fail(path, where_csv(row + 1, 1), std::string("expected the '") + name + "' header row, got '" + f[0] + "'");
    }
    ++row;
    return f;
  };
  const auto scorer = header_row("scorer", false);
  const auto individuals = header_row("individuals", true);
  const size_t bodyparts_line = row + 1;
  const auto bodyparts = header_row("bodyparts", false);
  const size_t coords_line = row + 1;
  const auto coords = header_row("coords", false);
  n = scorer.size();
  if (n < 2) fail(path, "line 1", "no data columns");
  if (!individuals.empty() && individuals.size() != n)
    fail(path, "line 2", "header row has " + std::to_string(individuals.size()) + " fields, the scorer row " + std::to_string(n));
  if (bodyparts.size() != n)
    fail(path, where_csv(bodyparts_line, 0), "header row has " + std::to_string(bodyparts.size()) + " fields, the scorer row " + std::to_string(n));
  if (coords.size() != n)
    fail(path, where_csv(coords_line, 0), "header row has " + std::to_string(coords.size()) + " fields, the scorer row " + std::to_string(n));

  // Columns of the chosen individual.
  std::string who = o.individual;
  if (!individuals.empty() && who.empty()) {
    std::set<std::string> all(individuals.begin() + 1, individuals.end());
    if (all.size() > 1) {
      std::string list;
      list = join(all);
      fail(path, "line 2", "multi-animal file with individuals " + list + ": choose one (individual option)");
    }
    who = *all.begin();
  }
  for (size_t c = 1; c < n; ++c) {
    if (!individuals.empty() && individuals[c] != who) continue;
    const std::string& bp = bodyparts[c];
    const std::string& co = coords[c];
    const size_t ln = coords_line;
    int a = co == "x" ? 0 : co == "y" ? 1 : co == "z" ? 2 : co == "likelihood" ? 3 : -1;
    if (a < 0) fail(path, where_csv(ln, c + 1), "coords '" + co + "': expected x, y, z or likelihood");
    if (bp.empty()) fail(path, where_csv(bodyparts_line, c + 1), "empty body part name");
    auto [it, fresh] = cols.try_emplace(bp);
    if (fresh) {
      it->second.fill(-1);
      parts.push_back(bp);
    }
    if (it->second[a] >= 0) fail(path, where_csv(ln, c + 1), "body part '" + bp + "' has a second '" + co + "' column");
    it->second[a] = static_cast<int>(c);
  }
  if (parts.empty()) fail(path, "line 2", "no columns for individual '" + who + "'");
  for (const auto& bp : parts)
    if (cols[bp][2] < 0)
      fail(path, where_csv(coords_line, 0), "body part '" + bp + "' has no z column: a 2D DeepLabCut file? (expected 3D x, y, z)");
    else if (cols[bp][0] < 0 || cols[bp][1] < 0)
      fail(path, where_csv(coords_line, 0), "body part '" + bp + "' lacks an x or y column");
  names_ = parts;
  min_score = o.min_score;
  }

  bool next(KeypointTrack& t) override {
    std::string line;
    if (!lines.next(line)) return false;
    const size_t ln = lines.line_number();
    if (line.empty()) {
      if (!lines.next(line)) return false;
      fail(path, where_csv(ln, 0), "empty line");
    }
    const auto fields = split_commas(line);
    check_fields(path, fields, n, ln);
    t.frames.push_back(frame_number(path, fields[0], ln, 1, "index"));
    for (const auto& bp : parts) {
      const auto& c = cols[bp];
      float p[3];
      bool ok = true;
      for (int a = 0; a < 3; ++a) {
        const double v = number_or_nan(path, fields[c[a]], ln, c[a] + 1, bp + " " + "xyz"[a]);
        p[a] = static_cast<float>(v);
        ok = ok && fits_float(v);
      }
      if (c[3] >= 0) {
        const double l = number_or_nan(path, fields[c[3]], ln, c[3] + 1, bp + " likelihood");
        if (min_score > 0 && (std::isnan(l) || l < min_score)) ok = false;
      }
      for (int a = 0; a < 3; ++a) t.xyz.push_back(ok ? p[a] : kNaN);
      t.observed.push_back(ok ? 1 : 0);
    }
    return true;
  }

 private:
  std::string path;
  LineReader lines;
  size_t n = 0;  // fields per line
  double min_score = 0;
  std::vector<std::string> parts;
  std::map<std::string, std::array<int, 4>> cols;  // x, y, z, likelihood
};
}  // namespace

std::unique_ptr<CsvKeypointRows> open_dlc_csv(const std::string& path, const KeypointReadOptions& o) {
  return std::make_unique<DlcRows>(path, o);
}

KeypointTrack read_dlc_csv(const std::string& path, const KeypointReadOptions& o) {
  const auto rows = open_dlc_csv(path, o);
  KeypointTrack t;
  t.keypoint_names = rows->names();
  while (rows->next(t)) {
  }
  return t;
}

}  // namespace ratbody::io::detail
