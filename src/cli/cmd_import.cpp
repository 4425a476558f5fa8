// ratbody import: a lab's keypoint file (any format io::read_keypoints reads) plus a keypoint map into a ratbody
// dataset (docs/dataset-format.md), one session of one animal. Points of the lab's skeleton beyond the model's
// keypoints can be made markers (label manual): the map's optional "markers" list or --markers names them, so a lab
// with a rich skeleton trains a model of its own denser points without beads. Temporal splits are cut as the paper's
// (12 equal parts: D1-a test part 1, validation part 2, training parts 3-12; D1-b test part 12, validation part 11,
// training parts 1-10). Keypoints the map leaves out, or that no frame observes, are not in the dataset's list
// (DANNCE's skeletons have no eyes). The dataset is written into OUT.partial and renamed onto OUT, so a failed
// import leaves nothing that looks like a dataset.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "ratbody/data/dataset.hpp"
#include "ratbody/error.hpp"
#include "ratbody/io/keypoints.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}

bool plain_name(const std::string& s) {
  return !s.empty() && s.find_first_of(",\"\r\n") == std::string::npos;
}

int run(const std::vector<std::string>& argv) {
  Args a("import", "Turn a keypoint file and a keypoint map into a ratbody dataset with the paper's temporal splits.");
  a.required_option("keypoints", "keypoint file: Anipose CSV, DANNCE .mat, sleap-anipose .h5, DeepLabCut CSV/HDF5 (docs/input-formats.md)")
      .required_option("map", "keypoint map JSON (assets/maps/); may list \"markers\": the skeleton's other points to keep as markers")
      .required_option("out", "output folder, created (must not exist): the dataset (docs/dataset-format.md)")
      .option("format", "auto", "auto, anipose, dannce, sleap or dlc")
      .option("markers", "", "comma-separated points of the file's skeleton to keep as markers (label manual), added to the map's list")
      .required_option("fps", "frames per second of the recording (not every format stores it)")
      .option("session", "", "session name (default: the file's name without extension)")
      .option("individual", "animal", "the animal's name")
      .required_option("age-weeks", "the animal's age in weeks (individuals.csv holds it)")
      .option("units", "auto", "units of the file: auto (checked to be mm), mm, cm or m")
      .option("up", "auto", "the file's up axis: auto (checked to be +z), +z, -z, +y, -y, +x or -x")
      .option("min-score", "0", "points scored below this are missing (Anipose _score, DANNCE p_max, DLC likelihood)")
      .option("track", "0", "sleap-anipose: which track");
  if (!a.parse(argv)) return kExitOk;
  const std::string path = a.str("keypoints"), map_path = a.str("map"), out = a.str("out");
  const double fps = a.number_in("fps", 0, 1e6, Ends::open_low);
  const double age = a.number_in("age-weeks", 0, 1e4, Ends::open_low);
  if (fs::exists(out)) throw BadInput("import: " + out + " exists; give a new directory");
  const std::string partial = out + ".partial";
  if (fs::exists(partial)) throw BadInput("import: " + partial + " exists (a failed import?); remove it first");
  const std::string session = a.str("session").empty() ? fs::path(path).stem().string() : a.str("session");
  const std::string individual = a.str("individual");
  if (!plain_name(session)) throw BadInput("import: --session '" + session + "' must be non-empty without commas, quotes or line breaks");
  if (!plain_name(individual)) throw BadInput("import: --individual must be non-empty without commas, quotes or line breaks");

  // The map: the keypoint map proper (io::parse_keypoint_map) and its optional "markers" list.
  std::ifstream mf(map_path);
  if (!mf) throw InputError(map_path + ": cannot open the keypoint map");
  std::stringstream mtext;
  mtext << mf.rdbuf();
  nlohmann::json mj;
  try {
    mj = nlohmann::json::parse(mtext.str());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(map_path + ": not JSON (" + e.what() + ")");
  }
  std::vector<std::string> marker_names;
  if (mj.is_object() && mj.contains("markers")) {
    const auto& m = mj["markers"];
    if (!m.is_array()) throw InputError(map_path + ": field markers: expected a list of the skeleton's point names");
    for (size_t i = 0; i < m.size(); ++i) {
      if (!m[i].is_string()) throw InputError(map_path + ": field markers[" + std::to_string(i) + "]: expected a point name");
      marker_names.push_back(m[i].get<std::string>());
    }
    mj.erase("markers");
  }
  const io::KeypointMap map = io::parse_keypoint_map(mj.dump(), map_path);
  for (const auto& n : split_list(a.str("markers"))) marker_names.push_back(n);

  io::KeypointReadOptions ro;
  ro.units = io::parse_units(a.str("units"));
  ro.up = io::parse_up_axis(a.str("up"));
  ro.min_score = a.number("min-score");
  ro.track = static_cast<int>(a.integer_in("track", 0, 1000000));
  const io::KeypointFormat format = io::parse_keypoint_format(a.str("format"));
  const io::KeypointTrack source = io::read_source_points(path, format, &map, ro);
  const io::KeypointTrack kp = io::apply_map(source, map);
  if (ro.up == io::UpAxis::automatic) io::check_up_axis(kp);
  const size_t F = kp.num_frames();
  if (F < 12) throw InputError(path + ": " + std::to_string(F) + " frames; the paper's splits need at least 12");
  for (size_t f = 1; f < F; ++f)
    if (kp.frames[f] <= kp.frames[f - 1]) throw InputError(path + ": frame numbers must increase (frame index " + std::to_string(f) + ")");
  if (kp.frames[0] < 0) throw InputError(path + ": negative frame number");

  // The markers: the file's own points, by name; each must exist and not be one of the mapped keypoints.
  std::vector<size_t> marker_index;
  {
    std::vector<std::string> seen;
    for (const auto& n : marker_names) {
      if (std::find(seen.begin(), seen.end(), n) != seen.end()) throw InputError(map_path + ": marker " + n + " named twice");
      seen.push_back(n);
      const auto it = std::find(source.keypoint_names.begin(), source.keypoint_names.end(), n);
      if (it == source.keypoint_names.end()) {
        std::string have;
        for (const auto& s : source.keypoint_names) have += (have.empty() ? "" : ", ") + s;
        throw InputError(map_path + ": marker " + n + " is not a point of " + path + " (it has " + have + ")");
      }
      if (std::find(map.sources.begin(), map.sources.end(), n) != map.sources.end())
        throw InputError(map_path + ": marker " + n + " is also mapped to a keypoint; a point is one or the other");
      if (!plain_name(n)) throw InputError(map_path + ": marker " + n + ": names may not hold commas, quotes or line breaks");
      marker_index.push_back(static_cast<size_t>(it - source.keypoint_names.begin()));
    }
  }

  // The keypoints the dataset lists: those the map names and some frame observes.
  std::vector<size_t> kept;
  std::string dropped;
  for (size_t k = 0; k < kp.num_keypoints(); ++k) {
    size_t n = 0;
    for (size_t f = 0; f < F; ++f) n += kp.is_observed(f, k);
    if (n > 0) kept.push_back(k);
    else dropped += (dropped.empty() ? "" : ", ") + kp.keypoint_names[k] + (map.sources[k].empty() ? " (not in the map)" : " (never observed)");
  }
  data::Dataset d;
  d.fps = fps;
  for (size_t k : kept) d.keypoint_names.push_back(kp.keypoint_names[k]);
  for (size_t f = 0; f < F; ++f) {
    for (size_t k : kept)
      if (kp.is_observed(f, k)) {
        const float* p = kp.point(f, k);
        d.keypoints.push_back({session, kp.frames[f], individual, kp.keypoint_names[k], p[0], p[1], p[2]});
      }
    for (size_t i = 0; i < marker_index.size(); ++i)
      if (source.is_observed(f, marker_index[i])) {
        const float* p = source.point(f, marker_index[i]);
        d.markers.push_back({session, kp.frames[f], individual, marker_names[i], p[0], p[1], p[2], "manual"});
      }
  }

  // The paper's splits over 12 equal parts of the session (part k: frame indices [k F/12, (k+1) F/12 - 1]).
  auto part = [&](size_t k) {
    return data::FrameRange{session, kp.frames[k * F / 12], kp.frames[(k + 1) * F / 12 - 1]};
  };
  data::Split a_split, b_split;
  a_split.test = {part(0)}, a_split.val = {part(1)};
  for (size_t k = 2; k < 12; ++k) a_split.train.push_back(part(k));
  b_split.test = {part(11)}, b_split.val = {part(10)};
  for (size_t k = 0; k < 10; ++k) b_split.train.push_back(part(k));
  d.splits["D1-a"] = a_split;
  d.splits["D1-b"] = b_split;

  // The reference frame: among the frames that are training frames of both splits (parts 3-10) and observe every
  // listed keypoint and the most markers, the one whose nose (or head) stands highest above the tail base: the
  // canonical pose is the rat standing on its hind feet (docs/model.md).
  int best = -1;
  double best_height = -1e300;
  size_t best_markers = 0;
  auto index_of = [&](const char* name) {
    const auto it = std::find(d.keypoint_names.begin(), d.keypoint_names.end(), name);
    return it == d.keypoint_names.end() ? -1 : static_cast<int>(it - d.keypoint_names.begin());
  };
  int head = index_of("nose");
  if (head < 0) head = index_of("ear_left");
  const int tail = index_of("tail_base");
  for (size_t f = 2 * F / 12; f < 10 * F / 12; ++f) {
    bool all = true;
    for (size_t k : kept) all = all && kp.is_observed(f, k);
    if (!all) continue;
    size_t markers = 0;
    for (size_t i : marker_index) markers += source.is_observed(f, i);
    const double height = head >= 0 && tail >= 0 ? kp.point(f, kept[head])[2] - kp.point(f, kept[tail])[2] : 0;
    if (markers > best_markers || (markers == best_markers && height > best_height))
      best = static_cast<int>(f), best_height = height, best_markers = markers;
  }
  if (best < 0) {
    std::string names;
    for (const auto& n : d.keypoint_names) names += (names.empty() ? "" : ", ") + n;
    throw InputError(path + ": no frame of parts 3-10 observes every keypoint (" + names + "); the dataset needs one as its reference frame");
  }
  d.individuals.push_back({individual, age, session, kp.frames[static_cast<size_t>(best)]});

  // Written whole into OUT.partial, read back by the strict reader, then renamed onto OUT.
  try {
    data::write_dataset(partial, d);  // makes the folder (an InputError naming it when it cannot)
    (void)data::read_dataset(partial);
    fs::rename(partial, out);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(partial, ec);
    throw;
  }
  std::printf("import: %s (%s, %s, up %s): %zu frames of %s in session %s, %zu keypoints (%s)", path.c_str(),
              kp.source_format.c_str(), kp.source_units.c_str(), kp.source_up.c_str(), F, individual.c_str(), session.c_str(),
              d.keypoint_names.size(), [&] {
                std::string s;
                for (const auto& n : d.keypoint_names) s += (s.empty() ? "" : ", ") + n;
                return s;
              }().c_str());
  if (!dropped.empty()) std::printf("; left out: %s", dropped.c_str());
  std::printf("\nimport: %zu markers (label manual): %zu observations", marker_names.size(), d.markers.size());
  std::printf("; reference frame %d (every keypoint, %zu markers, head %.1f mm above the tail base)\n",
              kp.frames[static_cast<size_t>(best)], best_markers, best_height);
  std::printf("import: splits D1-a (test part 1, validation part 2, training parts 3-12) and D1-b (test 12, validation 11, "
              "training 1-10) of %zu frames each part; wrote %s\n", F / 12, out.c_str());
  return kExitOk;
}

const CommandRegistration registration("import", {"a keypoint file and a map into a ratbody dataset with the paper's splits", run});

}  // namespace
}  // namespace ratbody::cli
