// Test support: the welded dm_control rat skin as a mesh in mm (read by the simulator's reader,
// src/sim/skin.hpp), and ten keypoints on it.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "ratbody/geom/closest_point.hpp"
#include "ratbody/geom/mesh.hpp"
#include "sim/assets.hpp"
#include "sim/skin.hpp"

namespace ratbody::test {

inline geom::Mesh welded_rat() {
  const sim::WeldedSkin w = sim::weld(sim::read_skn(sim::rodent_skin(), "rodent_walker_skin.skn"));
  geom::Mesh m;
  m.V.resize(static_cast<Eigen::Index>(w.vertices.size()), 3);
  m.F.resize(static_cast<Eigen::Index>(w.faces.size()), 3);
  for (size_t i = 0; i < w.vertices.size(); ++i) m.V.row(i) = 1000.0 * w.vertices[i].transpose();  // m → mm
  for (size_t f = 0; f < w.faces.size(); ++f) m.F.row(f) << w.faces[f][0], w.faces[f][1], w.faces[f][2];
  return m;
}

// Ten keypoints (nose, eyes, ears, front paws, back paws, tail base): the surface points nearest to
// anatomical places of the bind pose, in mm.
inline std::vector<geom::SurfacePoint> rat_keypoints(const geom::Mesh& m) {
  const std::vector<Eigen::Vector3d> anat = {{160, 0, 80},    {128, 12, 96},   {128, -12, 96},  {100, 18, 108},
                                             {100, -18, 108}, {88.8, 43, 1.4}, {88.8, -43, 1.4}, {-43, 41, 1},
                                             {-43, -41, 1},   {-62, 0, 72}};
  const geom::ClosestPointTree tree(m);
  std::vector<geom::SurfacePoint> out;
  for (const auto& p : anat) out.push_back(tree.query(p).where);
  return out;
}

}  // namespace ratbody::test
