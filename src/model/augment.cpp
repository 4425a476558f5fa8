// Left-right mirroring of frames (include/ratbody/model/augment.hpp).
#include "ratbody/model/augment.hpp"

#include <Eigen/Core>
#include <cctype>

namespace ratbody::model {

std::optional<std::string> mirror_name(const std::string& n) {
  const std::pair<const char*, const char*> swaps[] = {{"_left", "_right"}, {"_right", "_left"}, {"Left", "Right"}, {"Right", "Left"}};
  for (const auto& [a, b] : swaps) {
    const auto p = n.find(a);
    if (p != std::string::npos) return n.substr(0, p) + b + n.substr(p + std::string(a).size());
  }
  if (n.size() >= 2 && (n.back() == 'L' || n.back() == 'R') && std::islower(static_cast<unsigned char>(n[n.size() - 2])))
    return n.substr(0, n.size() - 1) + (n.back() == 'L' ? "R" : "L");
  return std::nullopt;
}

std::optional<Frame> mirror_frame(const Frame& f, const std::vector<std::string>& names, const std::set<std::string>& marker_ids) {
  const auto b = body_frame(f.keypoints, f.observed, BodyFrameRoles::from_names(names));
  if (!b) return std::nullopt;
  const Eigen::Matrix3d M = b->R * Eigen::Vector3d(1, -1, 1).asDiagonal() * b->R.transpose();
  auto reflect = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return b->origin + M * (x - b->origin); };
  Frame g = f;
  const auto K = static_cast<Eigen::Index>(names.size());
  for (Eigen::Index k = 0; k < K; ++k) {
    Eigen::Index to = k;
    if (const auto t = mirror_name(names[static_cast<size_t>(k)]))
      for (Eigen::Index q = 0; q < K; ++q)
        if (names[static_cast<size_t>(q)] == *t) to = q;
    g.observed[static_cast<size_t>(to)] = f.observed[static_cast<size_t>(k)];
    g.keypoints.row(to) = f.observed[static_cast<size_t>(k)] ? Eigen::RowVector3d(reflect(f.keypoints.row(k).transpose()).transpose())
                                                             : Eigen::RowVector3d(Eigen::RowVector3d::Zero());
  }
  g.markers.clear();
  for (const auto& [id, x] : f.markers) {
    const auto t = mirror_name(id);
    g.markers[t && marker_ids.count(*t) ? *t : id] = reflect(x);
  }
  return g;
}

}  // namespace ratbody::model
