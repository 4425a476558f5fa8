#include "sim/skinning.hpp"

#include "ratbody/error.hpp"

namespace ratbody::sim {

std::vector<int> bone_bodies(const Skeleton& skel, const WeldedSkin& skin) {
  std::vector<int> out;
  for (const auto& name : skin.bone_body) {
    int b = skel.body(name);
    if (b < 0) throw InputError("skin: bone '" + name + "' names no skeleton body");
    out.push_back(b);
  }
  return out;
}

std::vector<Eigen::Vector3d> skin_vertices(const WeldedSkin& skin, const std::vector<int>& body_of_bone,
                                           const std::vector<Eigen::Isometry3d>& body_world) {
  std::vector<Eigen::Isometry3d> bone(skin.bind_pos.size());
  for (size_t b = 0; b < bone.size(); ++b) {
    Eigen::Isometry3d bind = Eigen::Translation3d(skin.bind_pos[b]) * skin.bind_quat[b];
    bone[b] = body_world[body_of_bone[b]] * bind.inverse();
  }
  std::vector<Eigen::Vector3d> out(skin.vertices.size());
  for (size_t v = 0; v < out.size(); ++v) {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (const auto& [b, w] : skin.weights[v]) p += w * (bone[b] * skin.vertices[v]);
    out[v] = p;
  }
  return out;
}

}  // namespace ratbody::sim
