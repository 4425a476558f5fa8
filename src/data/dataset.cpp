// Writer and strict reader of the dataset format. CSV: a fixed header, comma-separated fields without quoting
// (names may not contain commas, quotes or newlines), numbers in mm with three decimals.
#include "ratbody/data/dataset.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "ratbody/error.hpp"
#include "ratbody/atomic_file.hpp"

namespace ratbody::data {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void write_file(const fs::path& path, const std::string& text) {
  write_file_atomically(path.string(), [&](std::ostream& f) { f << text; });
}

std::string slurp(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path.string() + ": cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", x);
  std::string s = b;
  return s == "-0.000" ? "0.000" : s;
}

bool valid_name(const std::string& s) {
  return !s.empty() && s.find_first_of(",\"\n\r") == std::string::npos;
}

// One CSV file, read line by line against its header; errors name file:line and the column.
struct Csv {
  std::string path;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;
  [[noreturn]] void fail(size_t row, const std::string& what) const {
    throw InputError(path + ":" + std::to_string(lines[row]) + ": " + what);
  }
  static Csv read(const fs::path& p, const std::string& header) {
    Csv c;
    c.path = p.string();
    std::istringstream in(slurp(p));
    std::string line;
    int lineno = 0;
    size_t ncol = std::count(header.begin(), header.end(), ',') + 1;
    bool seen_header = false;
    while (std::getline(in, line)) {
      ++lineno;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (!seen_header) {
        if (line != header) throw InputError(c.path + ":" + std::to_string(lineno) + ": header must be '" + header + "'");
        seen_header = true;
        continue;
      }
      if (line.empty()) throw InputError(c.path + ":" + std::to_string(lineno) + ": empty line");
      std::vector<std::string> f;
      size_t a = 0;
      for (;;) {
        size_t b = line.find(',', a);
        f.push_back(line.substr(a, b == std::string::npos ? std::string::npos : b - a));
        if (b == std::string::npos) break;
        a = b + 1;
      }
      if (f.size() != ncol)
        throw InputError(c.path + ":" + std::to_string(lineno) + ": " + std::to_string(f.size()) + " fields, expected " +
                         std::to_string(ncol));
      c.rows.push_back(std::move(f));
      c.lines.push_back(lineno);
    }
    if (!seen_header) throw InputError(c.path + ":1: empty file (no header)");
    return c;
  }
  double number(size_t r, size_t col, const char* name) const {
    const std::string& s = rows[r][col];
    double v = 0;
    auto res = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size() || !std::isfinite(v))
      fail(r, std::string(name) + ": '" + s + "' is not a number");
    return v;
  }
  // A position in mm: a number within 10 km of the origin (farther is no rat in a lab, and would overflow the
  // model's float arithmetic; the keypoint readers drop such points of a lab's file the same way).
  double coordinate(size_t r, size_t col, const char* name) const {
    const double v = number(r, col, name);
    if (std::fabs(v) > 1e7) fail(r, std::string(name) + ": '" + rows[r][col] + "' is farther than 10 km (1e7 mm) from the origin");
    return v;
  }
  int integer(size_t r, size_t col, const char* name) const {
    const std::string& s = rows[r][col];
    int v = 0;
    auto res = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size() || v < 0)
      fail(r, std::string(name) + ": '" + s + "' is not a non-negative integer");
    return v;
  }
  const std::string& name(size_t r, size_t col, const char* what) const {
    if (!valid_name(rows[r][col])) fail(r, std::string(what) + " is empty");
    return rows[r][col];
  }
};

// JSON with errors that name the line of a parse error.
json parse_json(const fs::path& p) {
  std::string text = slurp(p);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    size_t upto = std::min<size_t>(e.byte ? e.byte - 1 : 0, text.size());
    int line = 1 + int(std::count(text.begin(), text.begin() + upto, '\n'));
    throw InputError(p.string() + ":" + std::to_string(line) + ": " + e.what());
  } catch (const json::exception& e) {  // out_of_range: a number past double's range (found by fuzz_keypoint_map)
    throw InputError(p.string() + ": " + e.what());
  }
}

std::vector<FrameRange> read_ranges(const json& j, const std::string& where, const std::set<std::string>& sessions) {
  if (!j.is_array()) throw InputError(where + ": expected an array");
  std::vector<FrameRange> out;
  for (size_t i = 0; i < j.size(); ++i) {
    std::string w = where + "[" + std::to_string(i) + "]";
    const json& e = j[i];
    if (!e.is_object() || e.size() != 2 || !e.contains("session") || !e.contains("frames"))
      throw InputError(w + ": expected {\"session\": ..., \"frames\": [first, last]}");
    if (!e["session"].is_string()) throw InputError(w + ".session: expected a string");
    FrameRange r;
    r.session = e["session"];
    if (!sessions.count(r.session)) throw InputError(w + ".session: '" + r.session + "' is not a session of keypoints.csv");
    const json& f = e["frames"];
    if (!f.is_array() || f.size() != 2 || !f[0].is_number_integer() || !f[1].is_number_integer())
      throw InputError(w + ".frames: expected [first, last] integers");
    r.first = f[0];
    r.last = f[1];
    if (r.first < 0 || r.last < r.first) throw InputError(w + ".frames: need 0 <= first <= last");
    out.push_back(r);
  }
  return out;
}

json write_ranges(const std::vector<FrameRange>& rs) {
  json a = json::array();
  for (const auto& r : rs) a.push_back({{"session", r.session}, {"frames", {r.first, r.last}}});
  return a;
}

}  // namespace

std::string frame_image_path(const std::string& dir, const std::string& kind, const std::string& session,
                             const std::string& camera, int frame) {
  char f[16];
  std::snprintf(f, sizeof f, "%06d.png", frame);
  return (fs::path(dir) / kind / session / camera / f).string();
}

namespace {
// The dataset folder, made if missing; an InputError naming it when it cannot be (a path under a regular
// file, a folder the user may not write to).
void make_folder(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create the dataset folder: " + ec.message());
}
}  // namespace

void write_dataset(const std::string& dir, const Dataset& d) {
  make_folder(dir);
  json info = {{"format", "ratbody-dataset"}, {"version", 1},  {"units", "mm"},
               {"up", "+z"},               {"fps", d.fps}, {"keypoints", d.keypoint_names}};
  write_file(fs::path(dir) / "dataset.json", info.dump(2) + "\n");
  std::string s = "individual,age_weeks,reference_session,reference_frame\n";
  for (const auto& r : d.individuals) {
    char age[32];
    std::snprintf(age, sizeof age, "%g", r.age_weeks);
    s += r.individual + "," + age + "," + r.reference_session + "," + std::to_string(r.reference_frame) + "\n";
  }
  write_file(fs::path(dir) / "individuals.csv", s);
  std::string k = "session,frame,individual,keypoint,x,y,z\n";
  for (const auto& r : d.keypoints)
    k += r.session + "," + std::to_string(r.frame) + "," + r.individual + "," + r.keypoint + "," + num(r.x) + "," + num(r.y) +
         "," + num(r.z) + "\n";
  write_file(fs::path(dir) / "keypoints.csv", k);
  std::string m = "session,frame,individual,marker,x,y,z,label\n";
  for (const auto& r : d.markers)
    m += r.session + "," + std::to_string(r.frame) + "," + r.individual + "," + r.marker + "," + num(r.x) + "," + num(r.y) +
         "," + num(r.z) + "," + r.label + "\n";
  write_file(fs::path(dir) / "markers.csv", m);
  if (!d.splits.empty()) {
    json sp = json::object();
    for (const auto& [name, split] : d.splits) {
      json o = {{"train", write_ranges(split.train)}, {"val", write_ranges(split.val)}, {"test", write_ranges(split.test)}};
      if (!split.train_semi_auto.empty()) o["train_semi_auto"] = write_ranges(split.train_semi_auto);
      sp[name] = o;
    }
    write_file(fs::path(dir) / "splits.json", sp.dump(2) + "\n");
  }
  if (d.calibration) write_calibration((fs::path(dir) / "calibration.toml").string(), *d.calibration);
}

Dataset read_dataset(const std::string& dir) {
  Dataset d;
  fs::path root(dir);
  const std::string info_path = (root / "dataset.json").string();
  json info = parse_json(info_path);
  if (!info.is_object()) throw InputError(info_path + ": expected an object");
  static const std::set<std::string> keys = {"format", "version", "units", "up", "fps", "keypoints"};
  for (const auto& [k, v] : info.items())
    if (!keys.count(k)) throw InputError(info_path + ": unknown field '" + k + "'");
  for (const auto& k : keys)
    if (!info.contains(k)) throw InputError(info_path + ": missing field '" + k + "'");
  if (info["format"] != "ratbody-dataset") throw InputError(info_path + ": format: expected \"ratbody-dataset\"");
  if (info["version"] != 1) throw InputError(info_path + ": version: only version 1 is known");
  if (info["units"] != "mm") throw InputError(info_path + ": units: expected \"mm\"");
  if (info["up"] != "+z") throw InputError(info_path + ": up: expected \"+z\"");
  if (!info["fps"].is_number() || !(info["fps"].get<double>() > 0)) throw InputError(info_path + ": fps: expected a positive number");
  d.fps = info["fps"];
  if (!info["keypoints"].is_array() || info["keypoints"].empty()) throw InputError(info_path + ": keypoints: expected a non-empty array");
  std::set<std::string> kp_names;
  for (size_t i = 0; i < info["keypoints"].size(); ++i) {
    const json& k = info["keypoints"][i];
    if (!k.is_string() || !valid_name(k.get<std::string>()))
      throw InputError(info_path + ": keypoints[" + std::to_string(i) + "]: expected a name");
    if (!kp_names.insert(k.get<std::string>()).second)
      throw InputError(info_path + ": keypoints[" + std::to_string(i) + "]: '" + k.get<std::string>() + "' appears twice");
    d.keypoint_names.push_back(k);
  }

  Csv ind = Csv::read(root / "individuals.csv", "individual,age_weeks,reference_session,reference_frame");
  std::set<std::string> individuals;
  for (size_t r = 0; r < ind.rows.size(); ++r) {
    IndividualRow row{ind.name(r, 0, "individual"), ind.number(r, 1, "age_weeks"), ind.name(r, 2, "reference_session"),
                      ind.integer(r, 3, "reference_frame")};
    if (row.age_weeks <= 0) ind.fail(r, "age_weeks must be positive");
    if (!individuals.insert(row.individual).second) ind.fail(r, "individual '" + row.individual + "' appears twice");
    d.individuals.push_back(row);
  }

  Csv kp = Csv::read(root / "keypoints.csv", "session,frame,individual,keypoint,x,y,z");
  std::set<std::tuple<std::string, int, std::string, std::string>> seen;
  std::set<std::string> sessions;
  for (size_t r = 0; r < kp.rows.size(); ++r) {
    KeypointRow row{kp.name(r, 0, "session"), kp.integer(r, 1, "frame"), kp.name(r, 2, "individual"), kp.name(r, 3, "keypoint"),
                    kp.coordinate(r, 4, "x"), kp.coordinate(r, 5, "y"), kp.coordinate(r, 6, "z")};
    if (!individuals.count(row.individual)) kp.fail(r, "individual '" + row.individual + "' is not in individuals.csv");
    if (!kp_names.count(row.keypoint)) kp.fail(r, "keypoint '" + row.keypoint + "' is not in dataset.json");
    if (!seen.insert({row.session, row.frame, row.individual, row.keypoint}).second) kp.fail(r, "duplicate row");
    sessions.insert(row.session);
    d.keypoints.push_back(row);
  }

  Csv mk = Csv::read(root / "markers.csv", "session,frame,individual,marker,x,y,z,label");
  std::set<std::tuple<std::string, int, std::string, std::string>> mseen;
  for (size_t r = 0; r < mk.rows.size(); ++r) {
    MarkerRow row{mk.name(r, 0, "session"), mk.integer(r, 1, "frame"), mk.name(r, 2, "individual"), mk.rows[r][3],
                  mk.coordinate(r, 4, "x"), mk.coordinate(r, 5, "y"), mk.coordinate(r, 6, "z"), mk.rows[r][7]};
    if (!individuals.count(row.individual)) mk.fail(r, "individual '" + row.individual + "' is not in individuals.csv");
    if (row.label != "manual" && row.label != "semi_auto" && row.label != "unlabelled")
      mk.fail(r, "label '" + row.label + "' is not manual, semi_auto or unlabelled");
    if (row.label == "unlabelled" ? !row.marker.empty() : !valid_name(row.marker))
      mk.fail(r, row.label == "unlabelled" ? "an unlabelled row has no marker id" : "marker id is empty");
    if (!row.marker.empty() && !mseen.insert({row.session, row.frame, row.individual, row.marker}).second)
      mk.fail(r, "marker '" + row.marker + "' appears twice in this frame");
    sessions.insert(row.session);
    d.markers.push_back(row);
  }
  for (const auto& i : d.individuals)
    if (!sessions.count(i.reference_session))
      throw InputError((root / "individuals.csv").string() + ": reference_session '" + i.reference_session + "' of '" +
                       i.individual + "' has no rows");

  if (fs::exists(root / "splits.json")) {
    const std::string sp_path = (root / "splits.json").string();
    json sp = parse_json(sp_path);
    if (!sp.is_object()) throw InputError(sp_path + ": expected an object of splits");
    for (const auto& [name, s] : sp.items()) {
      std::string w = sp_path + ": " + name;
      if (!s.is_object()) throw InputError(w + ": expected an object");
      for (const auto& [k, v] : s.items())
        if (k != "train" && k != "val" && k != "test" && k != "train_semi_auto") throw InputError(w + ": unknown field '" + k + "'");
      for (const char* k : {"train", "val", "test"})
        if (!s.contains(k)) throw InputError(w + ": missing field '" + k + "'");
      Split out;
      out.train = read_ranges(s["train"], w + ".train", sessions);
      out.val = read_ranges(s["val"], w + ".val", sessions);
      out.test = read_ranges(s["test"], w + ".test", sessions);
      if (s.contains("train_semi_auto")) out.train_semi_auto = read_ranges(s["train_semi_auto"], w + ".train_semi_auto", sessions);
      d.splits[name] = out;
    }
  }
  if (fs::exists(root / "calibration.toml")) d.calibration = read_calibration((root / "calibration.toml").string());
  return d;
}

void write_truth_markers(const std::string& dir, const std::vector<TruthMarkerRow>& rows) {
  make_folder(dir);
  std::string t = "session,frame,individual,marker,x,y,z\n";
  for (const auto& r : rows)
    t += r.session + "," + std::to_string(r.frame) + "," + r.individual + "," + r.marker + "," + num(r.x) + "," + num(r.y) + "," +
         num(r.z) + "\n";
  write_file(fs::path(dir) / kTruthMarkersFile, t);
}

std::vector<TruthMarkerRow> read_truth_markers(const std::string& dir, const Dataset& d) {
  std::vector<TruthMarkerRow> out;
  const fs::path p = fs::path(dir) / kTruthMarkersFile;
  if (!fs::exists(p)) return out;
  std::set<std::string> individuals, sessions;
  for (const auto& i : d.individuals) individuals.insert(i.individual);
  for (const auto& k : d.keypoints) sessions.insert(k.session);
  for (const auto& m : d.markers) sessions.insert(m.session);
  Csv c = Csv::read(p, "session,frame,individual,marker,x,y,z");
  std::set<std::tuple<std::string, int, std::string, std::string>> seen;
  for (size_t r = 0; r < c.rows.size(); ++r) {
    TruthMarkerRow row{c.name(r, 0, "session"), c.integer(r, 1, "frame"), c.name(r, 2, "individual"), c.name(r, 3, "marker"),
                       c.coordinate(r, 4, "x"), c.coordinate(r, 5, "y"), c.coordinate(r, 6, "z")};
    if (!sessions.count(row.session)) c.fail(r, "session: '" + row.session + "' has no rows in keypoints.csv or markers.csv");
    if (!individuals.count(row.individual)) c.fail(r, "individual: '" + row.individual + "' is not in individuals.csv");
    const size_t slash = row.marker.find('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == row.marker.size())
      c.fail(r, "marker: '" + row.marker + "' is not <individual>/<marker id>");
    if (!individuals.count(row.marker.substr(0, slash)))
      c.fail(r, "marker: individual '" + row.marker.substr(0, slash) + "' of '" + row.marker + "' is not in individuals.csv");
    if (!seen.insert({row.session, row.frame, row.individual, row.marker}).second)
      c.fail(r, "marker: '" + row.marker + "' appears twice in this frame");
    out.push_back(std::move(row));
  }
  return out;
}

}  // namespace ratbody::data
