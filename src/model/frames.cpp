#include "ratbody/model/frames.hpp"

#include <tuple>

namespace ratbody::model {

int Frame::observed_count() const {
  int n = 0;
  for (bool o : observed) n += o;
  return n;
}

std::vector<Frame> dataset_frames(const data::Dataset& d) {
  const int K = static_cast<int>(d.keypoint_names.size());
  std::map<std::string, int> kp;
  for (int i = 0; i < K; ++i) kp[d.keypoint_names[i]] = i;
  std::map<std::tuple<std::string, std::string, int>, Frame> by_key;
  for (const auto& r : d.keypoints) {
    Frame& f = by_key[{r.session, r.individual, r.frame}];
    if (f.observed.empty()) {
      f.session = r.session, f.individual = r.individual, f.frame = r.frame;
      f.keypoints = Eigen::MatrixXd::Zero(K, 3);
      f.observed.assign(K, false);
    }
    const int i = kp.at(r.keypoint);  // the reader checked the names
    f.keypoints.row(i) << r.x, r.y, r.z;
    f.observed[i] = true;
  }
  for (const auto& m : d.markers) {
    if (m.label == "unlabelled") continue;
    auto it = by_key.find({m.session, m.individual, m.frame});
    if (it != by_key.end()) it->second.markers[m.marker] = Eigen::Vector3d(m.x, m.y, m.z);
  }
  std::vector<Frame> out;
  out.reserve(by_key.size());
  for (auto& [key, f] : by_key) out.push_back(std::move(f));
  return out;
}

std::vector<Frame> frames_in(const std::vector<Frame>& frames, const std::vector<data::FrameRange>& ranges,
                             bool labelled_only) {
  std::vector<Frame> out;
  for (const auto& f : frames) {
    if (labelled_only && f.markers.empty()) continue;
    for (const auto& r : ranges)
      if (r.session == f.session && f.frame >= r.first && f.frame <= r.last) {
        out.push_back(f);
        break;
      }
  }
  return out;
}

}  // namespace ratbody::model
