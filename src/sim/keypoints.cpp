// The 10 keypoints as vertices of the welded skin, found once on the rest model by anatomical rules.
#include <cmath>
#include <limits>
#include <stdexcept>

#include "sim/individual.hpp"

namespace ratbody::sim {

namespace {
double bone_weight(const Rig& r, int v, const std::string& body) {
  double w = 0;
  for (const auto& [b, x] : r.skin.weights[v])
    if (r.skin.bone_body[b] == body) w += x;
  return w;
}

// The vertex maximising `score` among those `keep` accepts.
template <class Keep, class Score>
int best_vertex(const Rig& r, Keep keep, Score score) {
  int best = -1;
  double s = -std::numeric_limits<double>::infinity();
  for (int v = 0; v < static_cast<int>(r.skin.vertices.size()); ++v) {
    if (!keep(v, r.skin.vertices[v])) continue;
    double x = score(r.skin.vertices[v]);
    if (x > s) s = x, best = v;
  }
  if (best < 0) throw std::logic_error("keypoints: no vertex fits a keypoint rule");
  return best;
}
}  // namespace

const std::vector<std::string>& keypoint_names() {
  static const std::vector<std::string> names = {"nose",           "eye_left",       "eye_right",
                                                 "ear_left",       "ear_right",      "paw_front_left",
                                                 "paw_front_right", "paw_back_left", "paw_back_right",
                                                 "tail_base"};
  return names;
}

const std::vector<int>& keypoint_vertices() {
  static const std::vector<int> ids = [] {
    const Rig& r = rodent_rig();
    Pose rest;
    rest.q.assign(r.skeleton.joints.size(), 0.0);
    auto world = forward_kinematics(r.skeleton, rest);
    auto skull = [&](int v, const Eigen::Vector3d&) { return bone_weight(r, v, "skull") > 0.5; };
    Eigen::Vector3d head = world[r.body("skull")].translation();
    // +x is forward and +z up, so +y is the rat's left.
    int nose = best_vertex(r, skull, [](const Eigen::Vector3d& p) { return p.x(); });
    Eigen::Vector3d tip = r.skin.vertices[nose];
    // Eyes: the most lateral point of the head two thirds of the way from the nose tip to the skull
    // origin, at the height of the skull origin.
    double ex = tip.x() - 0.65 * (tip.x() - head.x());
    auto eye = [&](double side) {
      return best_vertex(
          r, [&](int v, const Eigen::Vector3d& p) { return skull(v, p) && std::abs(p.x() - ex) < 0.006 && std::abs(p.z() - head.z()) < 0.006; },
          [&](const Eigen::Vector3d& p) { return side * p.y(); });
    };
    // Ears: the highest skull-skin point on each side (the pinnae stand up behind the eyes).
    auto ear = [&](double side) {
      return best_vertex(r, [&](int v, const Eigen::Vector3d& p) { return skull(v, p) && side * p.y() > 0.012; },
                         [](const Eigen::Vector3d& p) { return p.z(); });
    };
    // Paws: the skin vertex nearest each palm / sole site.
    auto nearest_to = [&](const Eigen::Vector3d& q) {
      return best_vertex(r, [](int, const Eigen::Vector3d&) { return true; },
                         [&](const Eigen::Vector3d& p) { return -(p - q).squaredNorm(); });
    };
    auto site = [&](const char* n) {
      int s = r.skeleton.site(n);
      if (s < 0) throw std::logic_error(std::string("keypoints: no site ") + n);
      return site_position(r.skeleton, world, s);
    };
    // Tail base: the dorsal skin point over the first caudal vertebra.
    Eigen::Vector3d c1 = world[r.body("vertebra_C1")].translation();
    int tail = best_vertex(r, [&](int, const Eigen::Vector3d& p) { return std::abs(p.x() - c1.x()) < 0.003 && std::abs(p.y()) < 0.004; },
                           [](const Eigen::Vector3d& p) { return p.z(); });
    return std::vector<int>{nose,
                            eye(+1),
                            eye(-1),
                            ear(+1),
                            ear(-1),
                            nearest_to(site("palm_L")),
                            nearest_to(site("palm_R")),
                            nearest_to(site("sole_L")),
                            nearest_to(site("sole_R")),
                            tail};
  }();
  return ids;
}

double model_nose_to_tail_base() {
  const Rig& r = rodent_rig();
  const auto& k = keypoint_vertices();
  return (r.skin.vertices[k[0]] - r.skin.vertices[k[9]]).norm();
}

}  // namespace ratbody::sim
