// Test support: random points on a mesh's surface and their positions.
#pragma once
#include <Eigen/Dense>

#include <random>
#include <vector>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::test {

// Random points on random faces (barycentric coordinates uniform on the triangle).
inline std::vector<geom::SurfacePoint> random_surface_points(const geom::Mesh& m, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<geom::SurfacePoint> out;
  for (int i = 0; i < count; ++i) {
    double a = u(rng), b = u(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    out.push_back({static_cast<int>(u(rng) * m.num_faces()) % m.num_faces(), Eigen::Vector3d(1 - a - b, a, b)});
  }
  return out;
}

// The points' positions on the mesh (V, F), one row each.
inline Eigen::MatrixXd positions(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                 const std::vector<geom::SurfacePoint>& pts) {
  Eigen::MatrixXd P(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) P.row(i) = geom::surface_point_position(V, F, pts[i]).transpose();
  return P;
}

}  // namespace ratbody::test
