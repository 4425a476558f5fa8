// Linear blend skinning as MuJoCo does it: each bone maps a bind-pose vertex by (body pose) * inverse(bind pose),
// and the posed vertex is the weight-blended sum of those.
#pragma once
#include <Eigen/Geometry>
#include <vector>

#include "sim/skeleton.hpp"
#include "sim/skin.hpp"

namespace ratbody::sim {

// `body_of_bone[b]`: the skeleton body that bone b follows (see bone_bodies()).
std::vector<int> bone_bodies(const Skeleton& skel, const WeldedSkin& skin);

std::vector<Eigen::Vector3d> skin_vertices(const WeldedSkin& skin, const std::vector<int>& body_of_bone,
                                           const std::vector<Eigen::Isometry3d>& body_world);

}  // namespace ratbody::sim
