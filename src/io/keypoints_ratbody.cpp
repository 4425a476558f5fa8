// The ratbody dataset format (docs/dataset-format.md) through data::read_dataset: one session and one
// individual's keypoints.csv rows as a track; a (frame, keypoint) without a row is not observed.
#include <algorithm>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

#include "io/io_util.hpp"
#include "io/keypoint_readers.hpp"
#include "ratbody/data/dataset.hpp"

namespace ratbody::io::detail {

KeypointTrack read_ratbody_dataset(const std::string& path, const KeypointReadOptions& o) {
  namespace fs = std::filesystem;
  // Either the dataset folder or its keypoints.csv.
  std::string dir = path;
  if (!fs::is_directory(path)) {
    if (fs::path(path).filename() != "keypoints.csv")
      fail(path, "", "a ratbody dataset is a folder (or its keypoints.csv), not this file");
    const fs::path parent = fs::path(path).parent_path();
    dir = (parent.empty() ? fs::current_path() : parent).string();
  }
  const data::Dataset d = data::read_dataset(dir);
  const std::string kp_file = (fs::path(dir) / "keypoints.csv").string();

  auto choose = [&](const std::string& asked, const std::set<std::string>& all, const char* what) {
    const std::string list = join(all);
    if (!asked.empty()) {
      if (!all.count(asked)) fail(kp_file, "", std::string("no ") + what + " '" + asked + "' (it has: " + list + ")");
      return asked;
    }
    if (all.empty()) fail(kp_file, "", "has no keypoint rows");
    if (all.size() > 1) fail(kp_file, "", std::string("holds several ") + what + "s (" + list + "): choose one");
    return *all.begin();
  };
  std::set<std::string> sessions, individuals;
  for (const auto& r : d.keypoints) sessions.insert(r.session);
  const std::string session = choose(o.session, sessions, "session");
  for (const auto& r : d.keypoints)
    if (r.session == session) individuals.insert(r.individual);
  const std::string individual = choose(o.individual, individuals, "individual");

  KeypointTrack t;
  t.keypoint_names = d.keypoint_names;
  const size_t K = t.keypoint_names.size();
  std::map<std::string, size_t> index;
  for (size_t k = 0; k < K; ++k) index[t.keypoint_names[k]] = k;
  std::map<int, size_t> frame_index;
  for (const auto& r : d.keypoints)
    if (r.session == session && r.individual == individual) frame_index.emplace(r.frame, 0);
  for (auto& [frame, i] : frame_index) {
    i = t.frames.size();
    t.frames.push_back(frame);
  }
  t.xyz.assign(t.frames.size() * K * 3, std::numeric_limits<float>::quiet_NaN());
  t.observed.assign(t.frames.size() * K, 0);
  for (const auto& r : d.keypoints) {
    if (r.session != session || r.individual != individual) continue;
    const size_t f = frame_index.at(r.frame), k = index.at(r.keypoint);  // read_dataset checked the names
    t.observed[f * K + k] = 1;
    float* p = t.xyz.data() + (f * K + k) * 3;
    p[0] = static_cast<float>(r.x);
    p[1] = static_cast<float>(r.y);
    p[2] = static_cast<float>(r.z);
  }
  return t;
}

}  // namespace ratbody::io::detail
