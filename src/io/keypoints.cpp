// Format detection, keypoint maps, the units check and mapping onto the model's keypoints.
#include "ratbody/io/keypoints.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <set>

#include "io/io_util.hpp"
#include "io/keypoint_readers.hpp"

namespace ratbody::io {
using detail::fail;
using detail::join;
namespace fs = std::filesystem;

std::vector<std::string> model_keypoint_names() { return {kModelKeypoints.begin(), kModelKeypoints.end()}; }

KeypointFormat parse_keypoint_format(const std::string& name) {
  static const std::pair<const char*, KeypointFormat> names[] = {
      {"auto", KeypointFormat::automatic}, {"ratbody", KeypointFormat::ratbody}, {"anipose", KeypointFormat::anipose},
      {"dannce", KeypointFormat::dannce},  {"sleap", KeypointFormat::sleap},     {"dlc", KeypointFormat::dlc}};
  for (const auto& [n, f] : names)
    if (name == n) return f;
  throw InputError("unknown keypoint format '" + name + "' (expected auto, ratbody, anipose, dannce, sleap or dlc)");
}

std::string format_name(KeypointFormat f) {
  switch (f) {
    case KeypointFormat::automatic: return "auto";
    case KeypointFormat::ratbody: return "ratbody";
    case KeypointFormat::anipose: return "anipose";
    case KeypointFormat::dannce: return "dannce";
    case KeypointFormat::sleap: return "sleap";
    case KeypointFormat::dlc: return "dlc";
  }
  return "?";
}

Units parse_units(const std::string& name) {
  if (name == "auto") return Units::automatic;
  if (name == "mm") return Units::mm;
  if (name == "cm") return Units::cm;
  if (name == "m") return Units::m;
  throw InputError("unknown units '" + name + "' (expected auto, mm, cm or m)");
}

UpAxis parse_up_axis(const std::string& name) {
  static const std::pair<const char*, UpAxis> names[] = {
      {"auto", UpAxis::automatic}, {"+z", UpAxis::pos_z}, {"z", UpAxis::pos_z}, {"-z", UpAxis::neg_z},
      {"+y", UpAxis::pos_y},       {"y", UpAxis::pos_y},  {"-y", UpAxis::neg_y}, {"+x", UpAxis::pos_x},
      {"x", UpAxis::pos_x},        {"-x", UpAxis::neg_x}};
  for (const auto& [n, a] : names)
    if (name == n) return a;
  throw InputError("unknown up axis '" + name + "' (expected auto, +z, -z, +y, -y, +x or -x)");
}

namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

std::string first_line(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) fail(path, "", "cannot open for reading");
  std::string line;
  std::getline(f, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

}  // namespace

KeypointFormat detect_keypoint_format(const std::string& path) {
  if (!fs::exists(path)) fail(path, "", "no such file or directory");
  if (fs::is_directory(path)) {
    if (fs::exists(fs::path(path) / "dataset.json")) return KeypointFormat::ratbody;
    fail(path, "", "a directory without dataset.json: not a ratbody dataset (give the keypoint file itself)");
  }
  const std::string ext = lower_extension(path);
  if (ext == ".mat") return KeypointFormat::dannce;
  if (ext == ".h5" || ext == ".hdf5") {
    detail::H5Id f = detail::h5_open_read(path);
    if (detail::h5_exists(f.get(), "tracks")) return KeypointFormat::sleap;
    if (detail::h5_exists(f.get(), "df_with_missing")) return KeypointFormat::dlc;
    fail(path, "", "HDF5 file with neither `tracks` (sleap-anipose) nor `df_with_missing` (DeepLabCut): pass the "
                   "format explicitly");
  }
  if (ext == ".csv") {
    const std::string line = first_line(path);
    if (line.rfind("session,frame,individual,keypoint,", 0) == 0) return KeypointFormat::ratbody;
    if (line.rfind("scorer,", 0) == 0) return KeypointFormat::dlc;
    const auto cols = detail::split_commas(line);
    const bool has_fnum = std::find(cols.begin(), cols.end(), "fnum") != cols.end();
    const bool has_x = std::any_of(cols.begin(), cols.end(),
                                   [](const std::string& c) { return c.size() > 2 && c.ends_with("_x"); });
    if (has_fnum && has_x) return KeypointFormat::anipose;
    fail(path, "line 1", "CSV header is none of ratbody keypoints.csv (session,frame,...), DeepLabCut (scorer,...) "
                         "or Anipose pose-3d (*_x, ..., fnum): pass the format explicitly");
  }
  fail(path, "", "cannot tell the keypoint format from the extension '" + ext +
                     "' (expected .csv, .h5, .hdf5, .mat or a dataset directory)");
}

// ---- maps ----------------------------------------------------------------------------------------------
KeypointMap parse_keypoint_map(const std::string& text, const std::string& origin) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number past double's range
    fail(origin, "", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) fail(origin, "", "expected a JSON object");
  for (const auto& [k, v] : j.items())
    if (k != "format" && k != "version" && k != "skeleton" && k != "source_keypoints" && k != "keypoints" &&
        k != "comment" && k != "surface_landmarks")
      fail(origin, "field " + k,
           "unknown field (expected format, version, skeleton, source_keypoints, keypoints, surface_landmarks, comment)");
  if (!j.contains("format") || j["format"] != "ratbody-keypoint-map")
    fail(origin, "field format", "expected \"ratbody-keypoint-map\"");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"] != 1)
    fail(origin, "field version", "expected 1");
  KeypointMap m;
  if (j.contains("skeleton")) {
    if (!j["skeleton"].is_string()) fail(origin, "field skeleton", "expected a string");
    m.skeleton = j["skeleton"];
  }
  if (j.contains("source_keypoints")) {
    const auto& s = j["source_keypoints"];
    if (!s.is_array() || s.empty()) fail(origin, "field source_keypoints", "expected a non-empty array of names");
    std::set<std::string> seen;
    for (size_t i = 0; i < s.size(); ++i) {
      if (!s[i].is_string() || s[i].get<std::string>().empty())
        fail(origin, "field source_keypoints[" + std::to_string(i) + "]", "expected a non-empty string");
      if (!seen.insert(s[i].get<std::string>()).second)
        fail(origin, "field source_keypoints[" + std::to_string(i) + "]", "repeats '" + s[i].get<std::string>() + "'");
      m.source_keypoints.push_back(s[i]);
    }
  }
  if (!j.contains("keypoints") || !j["keypoints"].is_object())
    fail(origin, "field keypoints", "expected an object naming, for each model keypoint, the user's point or null");
  const auto& kp = j["keypoints"];
  for (const auto& [k, v] : kp.items())
    if (std::find(kModelKeypoints.begin(), kModelKeypoints.end(), k) == kModelKeypoints.end())
      fail(origin, "field keypoints." + k, "not a model keypoint (expected one of nose, eye_left, eye_right, ear_left, "
                                           "ear_right, paw_front_left, paw_front_right, paw_back_left, paw_back_right, tail_base)");
  std::set<std::string> used;
  for (size_t k = 0; k < kModelKeypoints.size(); ++k) {
    const std::string key = kModelKeypoints[k];
    if (!kp.contains(key)) fail(origin, "field keypoints." + key, "missing (give the user's point name, or null if there is none)");
    const auto& v = kp[key];
    if (v.is_null()) continue;
    if (!v.is_string() || v.get<std::string>().empty())
      fail(origin, "field keypoints." + key, "expected the name of one of the user's points, or null");
    const std::string name = v;
    if (!used.insert(name).second) fail(origin, "field keypoints." + key, "'" + name + "' is already used for another keypoint");
    if (!m.source_keypoints.empty() &&
        std::find(m.source_keypoints.begin(), m.source_keypoints.end(), name) == m.source_keypoints.end())
      fail(origin, "field keypoints." + key, "'" + name + "' is not in source_keypoints");
    m.sources[k] = name;
  }
  if (j.contains("surface_landmarks")) {
    const auto& lm = j["surface_landmarks"];
    if (!lm.is_object())
      fail(origin, "field surface_landmarks", "expected an object naming, for each surface landmark (tail_middle, tail_end), the user's point");
    for (const auto& [k, v] : lm.items()) {
      if (!v.is_string() || v.get<std::string>().empty())
        fail(origin, "field surface_landmarks." + k, "expected the name of one of the user's points");
      const std::string name = v;
      if (!used.insert(name).second)
        fail(origin, "field surface_landmarks." + k, "'" + name + "' is already used for a keypoint or another landmark");
      if (!m.source_keypoints.empty() &&
          std::find(m.source_keypoints.begin(), m.source_keypoints.end(), name) == m.source_keypoints.end())
        fail(origin, "field surface_landmarks." + k, "'" + name + "' is not in source_keypoints");
      m.landmarks.push_back({k, name});
    }
  }
  return m;
}

KeypointMap read_keypoint_map(const std::string& path) {
  if (fs::is_directory(path)) fail(path, "", "is a directory, expected a map file (JSON)");
  std::ifstream f(path, std::ios::binary);
  if (!f) fail(path, "", "cannot open the map file");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return parse_keypoint_map(text, path);
}

namespace detail {
std::vector<std::string> names_from_map(const std::string& path, const KeypointMap* map, size_t k,
                                        const std::string& what) {
  if (!map || map->source_keypoints.empty())
    fail(path, what, "the file stores no point names: the map file must list them in \"source_keypoints\" (see "
                     "assets/maps/)");
  if (map->source_keypoints.size() != k)
    fail(path, what, "holds " + std::to_string(k) + " points per frame but the map's source_keypoints lists " +
                         std::to_string(map->source_keypoints.size()));
  return map->source_keypoints;
}
}  // namespace detail

// ---- units ---------------------------------------------------------------------------------------------
namespace detail {
bool frame_extent(const KeypointTrack& t, size_t f, std::vector<const float*>& pts, double& extent) {
  pts.clear();
  for (size_t k = 0; k < t.num_keypoints(); ++k)
    if (t.is_observed(f, k)) pts.push_back(t.point(f, k));
  if (pts.size() < 2) return false;
  double best = 0;
  for (size_t a = 0; a < pts.size(); ++a)
    for (size_t b = a + 1; b < pts.size(); ++b) {
      const double dx = pts[a][0] - pts[b][0], dy = pts[a][1] - pts[b][1], dz = pts[a][2] - pts[b][2];
      best = std::max(best, dx * dx + dy * dy + dz * dz);
    }
  extent = std::sqrt(best);
  return true;
}

double median_of(std::vector<double> extents) {
  if (extents.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(extents.begin(), extents.begin() + extents.size() / 2, extents.end());
  return extents[extents.size() / 2];
}
}  // namespace detail

double median_body_extent(const KeypointTrack& t) {
  std::vector<double> extents;
  std::vector<const float*> pts;
  double e;
  for (size_t f = 0; f < t.num_frames(); ++f)
    if (detail::frame_extent(t, f, pts, e)) extents.push_back(e);
  return detail::median_of(std::move(extents));
}

namespace {

// A rodent is 50–500 mm long; the window leaves room for a skeleton of a few close points and for a tail.
constexpr double kMinExtentMm = 15, kMaxExtentMm = 2000;

}  // namespace

namespace detail {
double units_scale(const std::string& path, const KeypointReadOptions& o, const std::function<double()>& median_extent,
                   std::string& units) {
  switch (o.units) {
    case Units::automatic: {
      const double e = median_extent();
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.4g", e);
      if (std::isnan(e))
        fail(path, "", "cannot check the units: no frame has two observed points (state the units, e.g. --units mm)");
      if (e == 0)
        fail(path, "", "cannot check the units: in most frames every observed point is at the same place (median body "
                                "extent 0); the keypoints are degenerate");
      if (e < 1.5)
        fail(path, "", std::string("looks like metres, not millimetres: the median body extent is ") + buf +
                                    " (a rodent in mm is 50-500); convert it or state the units (--units m)");
      if (e < kMinExtentMm)
        fail(path, "", std::string("looks like centimetres, not millimetres: the median body extent is ") + buf +
                                    " (a rodent in mm is 50-500); state the units (--units cm or --units mm)");
      if (e > kMaxExtentMm)
        fail(path, "", std::string("does not look like millimetres: the median body extent is ") + buf +
                                    " (a rodent in mm is 50-500); state the units (--units mm|cm|m)");
      units = "mm";
      return 1;
    }
    case Units::mm: units = "mm"; return 1;
    case Units::cm: units = "cm"; return 10;
    case Units::m: units = "m"; return 1000;
  }
  return 1;
}
}  // namespace detail

namespace {

// Farther than this from the origin (10 km) a point is no position of a rat in a lab: missing, as NaN is. It also
// keeps the model's float arithmetic finite (squared distances of such points stay below float's range).
constexpr double kFarthestMm = 1e7;

void drop_far_points(KeypointTrack& t) {
  for (size_t i = 0; i < t.observed.size(); ++i) {
    float* p = t.xyz.data() + 3 * i;
    if (!t.observed[i] || (std::fabs(p[0]) <= kFarthestMm && std::fabs(p[1]) <= kFarthestMm && std::fabs(p[2]) <= kFarthestMm))
      continue;
    t.observed[i] = 0;
    p[0] = p[1] = p[2] = std::numeric_limits<float>::quiet_NaN();
  }
}

// Rotations (determinant +1) that take the named axis onto +z.
void rotate_up(KeypointTrack& t, UpAxis up) {
  for (size_t i = 0; i + 2 < t.xyz.size(); i += 3) {
    const float x = t.xyz[i], y = t.xyz[i + 1], z = t.xyz[i + 2];
    float r[3] = {x, y, z};
    switch (up) {
      case UpAxis::automatic:
      case UpAxis::pos_z: break;
      case UpAxis::neg_z: r[0] = x, r[1] = -y, r[2] = -z; break;  // 180° about x
      case UpAxis::pos_y: r[0] = x, r[1] = -z, r[2] = y; break;   // +90° about x
      case UpAxis::neg_y: r[0] = x, r[1] = z, r[2] = -y; break;   // -90° about x
      case UpAxis::pos_x: r[0] = -z, r[1] = y, r[2] = x; break;   // -90° about y
      case UpAxis::neg_x: r[0] = z, r[1] = y, r[2] = -x; break;   // +90° about y
    }
    t.xyz[i] = r[0], t.xyz[i + 1] = r[1], t.xyz[i + 2] = r[2];
  }
}

}  // namespace

void detail::finish_points(KeypointTrack& t, double scale, UpAxis up) {
  if (scale != 1)
    for (float& v : t.xyz) v = static_cast<float>(v * scale);
  drop_far_points(t);
  if (up != UpAxis::automatic) rotate_up(t, up);
}

namespace {

// Eigen decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations; eigenvectors are V's columns.
void symmetric_eigen3(double A[3][3], double w[3], double V[3][3]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) V[i][j] = i == j;
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = A[0][1] * A[0][1] + A[0][2] * A[0][2] + A[1][2] * A[1][2];
    if (off < 1e-30 * (A[0][0] * A[0][0] + A[1][1] * A[1][1] + A[2][2] * A[2][2]) + 1e-300) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (A[p][q] == 0) continue;
        const double theta = (A[q][q] - A[p][p]) / (2 * A[p][q]);
        const double t = (theta >= 0 ? 1 : -1) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {  // A <- Jᵀ A J
          const double akp = A[k][p], akq = A[k][q];
          A[k][p] = c * akp - s * akq;
          A[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          const double apk = A[p][k], aqk = A[q][k];
          A[p][k] = c * apk - s * aqk;
          A[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = V[k][p], vkq = V[k][q];
          V[k][p] = c * vkp - s * vkq;
          V[k][q] = s * vkp + c * vkq;
        }
      }
  }
  for (int i = 0; i < 3; ++i) w[i] = A[i][i];
}

}  // namespace

// The paws stand on the floor: over all frames their positions spread along the floor and hardly across it,
// so the direction of least spread is the floor normal; it is oriented towards the head. +z must be within
// 45° of it.
void detail::check_up_axis_over(const std::string& path, const std::vector<std::string>& names, const TrackPasses& each) {
  const size_t K = names.size();
  auto find = [&](const char* n) {
    const auto it = std::find(names.begin(), names.end(), n);
    return it == names.end() ? -1 : static_cast<int>(it - names.begin());
  };
  std::vector<int> head, paws;
  for (const char* n : {"nose", "eye_left", "eye_right", "ear_left", "ear_right"})
    if (find(n) >= 0) head.push_back(find(n));
  for (const char* n : {"paw_front_left", "paw_front_right", "paw_back_left", "paw_back_right"})
    if (find(n) >= 0) paws.push_back(find(n));
  double mean[3] = {0, 0, 0};
  size_t n = 0;
  each([&](const KeypointTrack& t) {
    for (size_t f = 0; f < t.num_frames(); ++f)
      for (int k : paws)
        if (t.observed[f * K + k]) {
          for (int c = 0; c < 3; ++c) mean[c] += t.point(f, k)[c];
          ++n;
        }
  });
  if (n < 3) return;  // nothing to tell the floor by
  for (double& m : mean) m /= static_cast<double>(n);
  double C[3][3] = {};
  each([&](const KeypointTrack& t) {
    for (size_t f = 0; f < t.num_frames(); ++f)
      for (int k : paws)
        if (t.observed[f * K + k])
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) C[a][b] += (t.point(f, k)[a] - mean[a]) * (t.point(f, k)[b] - mean[b]);
  });
  double w[3], V[3][3];
  symmetric_eigen3(C, w, V);
  int lo = 0;
  for (int i = 1; i < 3; ++i)
    if (w[i] < w[lo]) lo = i;
  const double mid = std::min(w[(lo + 1) % 3], w[(lo + 2) % 3]);
  if (!(w[lo] < 0.25 * mid)) return;  // the paws do not lie on a plane: the check cannot tell
  double normal[3] = {V[0][lo], V[1][lo], V[2][lo]};
  // Orient towards the head: median over frames of (mean head − paw centroid) · normal.
  std::vector<double> side;
  each([&](const KeypointTrack& t) {
    for (size_t f = 0; f < t.num_frames(); ++f) {
      double h[3] = {0, 0, 0};
      int nh = 0;
      for (int k : head)
        if (t.observed[f * K + k]) {
          for (int c = 0; c < 3; ++c) h[c] += t.point(f, k)[c];
          ++nh;
        }
      if (nh > 0) side.push_back((h[0] / nh - mean[0]) * normal[0] + (h[1] / nh - mean[1]) * normal[1] + (h[2] / nh - mean[2]) * normal[2]);
    }
  });
  if (side.empty()) return;
  std::nth_element(side.begin(), side.begin() + side.size() / 2, side.end());
  if (side[side.size() / 2] < 0)
    for (double& c : normal) c = -c;
  if (normal[2] >= std::sqrt(0.5)) return;
  int best = 0;
  for (int c = 1; c < 3; ++c)
    if (std::fabs(normal[c]) > std::fabs(normal[best])) best = c;
  char buf[480];
  if (std::fabs(normal[best]) >= 0.9)
    std::snprintf(buf, sizeof buf,
                  "+z is not up: the paws' floor normal (towards the head) is (%.2f, %.2f, %.2f); up looks like %c%c "
                  "(state it: --up %c%c). If the file is +z up after all (a rat rearing in most frames tilts the paws' "
                  "plane), say so: --up +z",
                  normal[0], normal[1], normal[2], normal[best] < 0 ? '-' : '+', "xyz"[best], normal[best] < 0 ? '-' : '+',
                  "xyz"[best]);
  else
    std::snprintf(buf, sizeof buf,
                  "+z is not up: the paws' floor normal (towards the head) is (%.2f, %.2f, %.2f), along no axis of the "
                  "file; rotate the keypoints into a +z-up frame first. If the file is +z up after all (a rat rearing "
                  "in most frames tilts the paws' plane), say so: --up +z",
                  normal[0], normal[1], normal[2]);
  fail(path, "", buf);
}

void check_up_axis(const KeypointTrack& t) {
  detail::check_up_axis_over(t.source_path, t.keypoint_names, [&](const std::function<void(const KeypointTrack&)>& f) { f(t); });
}

KeypointTrack read_source_points(const std::string& path, KeypointFormat format, const KeypointMap* map,
                                 const KeypointReadOptions& o) {
  if (o.min_score < 0 || !std::isfinite(o.min_score)) throw InputError("min_score must be a finite number >= 0");
  if (format == KeypointFormat::automatic) format = detect_keypoint_format(path);
  if (!fs::exists(path)) fail(path, "", "no such file or directory");
  KeypointTrack t;
  switch (format) {
    case KeypointFormat::anipose: t = detail::read_anipose_csv(path, o); break;
    case KeypointFormat::dlc: {
      const std::string ext = lower_extension(path);
      t = (ext == ".h5" || ext == ".hdf5") ? detail::read_dlc_h5(path, map, o) : detail::read_dlc_csv(path, o);
      break;
    }
    case KeypointFormat::dannce: t = detail::read_dannce_mat(path, map, o); break;
    case KeypointFormat::sleap: t = detail::read_sleap_h5(path, map, o); break;
    case KeypointFormat::ratbody: t = detail::read_ratbody_dataset(path, o); break;
    case KeypointFormat::automatic: break;
  }
  t.source_format = format_name(format);
  t.source_path = path;
  if (t.num_frames() == 0) fail(path, "", "holds no frames");
  {
    std::set<int> seen;
    for (int f : t.frames)
      if (!seen.insert(f).second) fail(path, "", "frame " + std::to_string(f) + " appears twice");
  }
  if (map && !map->source_keypoints.empty() && map->source_keypoints != t.keypoint_names) {
    std::string got;
    got = join(t.keypoint_names);
    fail(path, "", "its points (" + got + ") are not the map's source_keypoints, in the same order");
  }
  const double scale = detail::units_scale(path, o, [&] { return median_body_extent(t); }, t.source_units);
  detail::finish_points(t, scale, o.up);
  static const char* up_names[] = {"+z", "+z", "-z", "+y", "-y", "+x", "-x"};
  t.source_up = up_names[static_cast<int>(o.up)];
  return t;
}

KeypointTrack apply_map(const KeypointTrack& src, const std::optional<KeypointMap>& map) {
  const size_t F = src.num_frames(), K = src.num_keypoints();
  std::array<int, 10> from{};
  for (size_t k = 0; k < kModelKeypoints.size(); ++k) {
    const std::string want = map ? map->sources[k] : std::string(kModelKeypoints[k]);
    from[k] = -1;
    if (want.empty()) continue;
    const auto it = std::find(src.keypoint_names.begin(), src.keypoint_names.end(), want);
    if (it == src.keypoint_names.end()) {
      std::string have;
      have = join(src.keypoint_names);
      if (map)
        fail(src.source_path, "", "the map names '" + want + "' for " + kModelKeypoints[k] +
                                      ", but the file has no such point (it has: " + have + ")");
      fail(src.source_path, "", std::string("has no point named '") + kModelKeypoints[k] +
                                    "' and no map was given: pass a map file naming the model's keypoints (it has: " +
                                    have + ")");
    }
    from[k] = static_cast<int>(it - src.keypoint_names.begin());
  }
  KeypointTrack t;
  t.keypoint_names = model_keypoint_names();
  t.frames = src.frames;
  t.source_format = src.source_format;
  t.source_path = src.source_path;
  t.source_units = src.source_units;
  t.source_up = src.source_up;
  t.xyz.assign(F * 10 * 3, std::numeric_limits<float>::quiet_NaN());
  t.observed.assign(F * 10, 0);
  for (size_t f = 0; f < F; ++f)
    for (size_t k = 0; k < 10; ++k) {
      if (from[k] < 0 || !src.observed[f * K + from[k]]) continue;
      t.observed[f * 10 + k] = 1;
      for (int c = 0; c < 3; ++c) t.xyz[(f * 10 + k) * 3 + c] = src.xyz[(f * K + from[k]) * 3 + c];
    }
  return t;
}

KeypointTrack landmark_track(const KeypointTrack& src, const KeypointMap& map) {
  const size_t F = src.num_frames(), K = src.num_keypoints(), L = map.landmarks.size();
  KeypointTrack t;
  t.frames = src.frames;
  t.source_format = src.source_format;
  t.source_path = src.source_path;
  t.source_units = src.source_units;
  t.source_up = src.source_up;
  std::vector<size_t> from;
  for (const auto& [landmark, point] : map.landmarks) {
    const auto it = std::find(src.keypoint_names.begin(), src.keypoint_names.end(), point);
    if (it == src.keypoint_names.end())
      fail(src.source_path, "", "the map names '" + point + "' for the surface landmark " + landmark +
                                    ", but the file has no such point (it has: " + join(src.keypoint_names) + ")");
    t.keypoint_names.push_back(landmark);
    from.push_back(static_cast<size_t>(it - src.keypoint_names.begin()));
  }
  t.xyz.assign(F * L * 3, std::numeric_limits<float>::quiet_NaN());
  t.observed.assign(F * L, 0);
  for (size_t f = 0; f < F; ++f)
    for (size_t l = 0; l < L; ++l) {
      if (!src.observed[f * K + from[l]]) continue;
      t.observed[f * L + l] = 1;
      for (int c = 0; c < 3; ++c) t.xyz[(f * L + l) * 3 + c] = src.xyz[(f * K + from[l]) * 3 + c];
    }
  return t;
}

KeypointTrack read_keypoints(const std::string& path, KeypointFormat format, const std::optional<KeypointMap>& map,
                             const KeypointReadOptions& options) {
  KeypointTrack t = apply_map(read_source_points(path, format, map ? &*map : nullptr, options), map);
  if (options.up == UpAxis::automatic) check_up_axis(t);
  return t;
}

}  // namespace ratbody::io
