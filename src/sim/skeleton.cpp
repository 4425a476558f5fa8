#include "sim/skeleton.hpp"

#include <stdexcept>

#include "ratbody/error.hpp"

namespace ratbody::sim {

namespace {
template <class V>
int find_named(const V& v, const std::string& name) {
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i].name == name) return static_cast<int>(i);
  return -1;
}

void copy_joints_and_sites(const MjModel& m, double scale, Skeleton& s) {
  for (const auto& j : m.joints)
    s.joints.push_back({j.name, j.cls, j.body, j.pos * scale, j.axis, j.type == "slide", j.range[0], j.range[1], j.limited});
  for (const auto& site : m.sites) s.sites.push_back({site.name, site.body, site.pos * scale});
}
}  // namespace

int Skeleton::body(const std::string& n) const { return find_named(bodies, n); }
int Skeleton::joint(const std::string& n) const { return find_named(joints, n); }
int Skeleton::site(const std::string& n) const { return find_named(sites, n); }

Skeleton Skeleton::scaled(double k) const {
  Skeleton s = *this;
  for (auto& b : s.bodies) b.pos *= k;
  for (auto& j : s.joints) {
    j.anchor *= k;
    if (j.slide) j.lo *= k, j.hi *= k;
  }
  for (auto& site : s.sites) site.pos *= k;
  return s;
}

Skeleton skeleton_from_xml(const MjModel& m, double scale) {
  Skeleton s;
  for (const auto& b : m.bodies) s.bodies.push_back({b.name, b.parent, b.pos * scale, b.quat});
  copy_joints_and_sites(m, scale, s);
  return s;
}

Skeleton skeleton_from_skin(const MjModel& m, const WeldedSkin& skin, double* fitted_scale) {
  std::vector<int> bone_of(m.bodies.size(), -1);
  for (size_t b = 0; b < skin.bone_body.size(); ++b) {
    int body = m.body(skin.bone_body[b]);
    if (body < 0) throw InputError("skin: bone '" + skin.bone_body[b] + "' names no body of model '" + m.name + "'");
    bone_of[body] = static_cast<int>(b);
  }
  Skeleton s;
  double num = 0, den = 0;  // least-squares scale of parent->child offsets: sum(a.b) / sum(b.b)
  for (size_t i = 0; i < m.bodies.size(); ++i) {
    const auto& b = m.bodies[i];
    if (bone_of[i] < 0) throw InputError("skin: body '" + b.name + "' has no bone");
    Eigen::Isometry3d bind = Eigen::Translation3d(skin.bind_pos[bone_of[i]]) * skin.bind_quat[bone_of[i]];
    Eigen::Isometry3d rel = bind;
    if (b.parent >= 0) {
      int pb = bone_of[b.parent];
      Eigen::Isometry3d parent = Eigen::Translation3d(skin.bind_pos[pb]) * skin.bind_quat[pb];
      rel = parent.inverse() * bind;
      num += rel.translation().dot(b.pos);
      den += b.pos.squaredNorm();
    }
    s.bodies.push_back({b.name, b.parent, rel.translation(), Eigen::Quaterniond(rel.rotation())});
  }
  double scale = den > 0 ? num / den : 1.0;
  if (fitted_scale) *fitted_scale = scale;
  copy_joints_and_sites(m, scale, s);
  return s;
}

std::vector<Eigen::Isometry3d> forward_kinematics(const Skeleton& skel, const Pose& pose) {
  if (pose.q.size() != skel.joints.size())
    throw std::invalid_argument("forward_kinematics: pose has " + std::to_string(pose.q.size()) + " values for " +
                                std::to_string(skel.joints.size()) + " joints");
  std::vector<Eigen::Isometry3d> world(skel.bodies.size());
  std::vector<std::vector<int>> joints_of(skel.bodies.size());
  for (size_t j = 0; j < skel.joints.size(); ++j) joints_of[skel.joints[j].body].push_back(static_cast<int>(j));
  for (size_t i = 0; i < skel.bodies.size(); ++i) {
    const auto& b = skel.bodies[i];
    Eigen::Isometry3d local = Eigen::Translation3d(b.pos) * b.quat;
    Eigen::Isometry3d x = b.parent >= 0 ? world[b.parent] * local : pose.root * local;
    for (int j : joints_of[i]) {
      const auto& jt = skel.joints[j];
      if (jt.slide) {
        x.translation() += x.linear() * jt.axis * pose.q[j];
        continue;
      }
      // Turn about the anchor: the anchor stays where it is in the world.
      Eigen::Vector3d anchor = x * jt.anchor;
      x.linear() = x.linear() * Eigen::AngleAxisd(pose.q[j], jt.axis).toRotationMatrix();
      x.translation() = anchor - x.linear() * jt.anchor;
    }
    world[i] = x;
  }
  return world;
}

Eigen::Vector3d site_position(const Skeleton& skel, const std::vector<Eigen::Isometry3d>& bodies, int site) {
  return bodies[skel.sites[site].body] * skel.sites[site].pos;
}

}  // namespace ratbody::sim
