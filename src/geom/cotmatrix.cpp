#include "ratbody/geom/cotmatrix.hpp"

#include <Eigen/Geometry>
#include <vector>

namespace ratbody::geom {

// ½ cot θ at corner c with edges a = v_{c+1} − v_c, b = v_{c+2} − v_c:  cot θ = (a·b) / ‖a × b‖.
Eigen::MatrixXd cotangent_half_weights(const Mesh& mesh) {
  Eigen::MatrixXd C(mesh.num_faces(), 3);
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d p = mesh.V.row(mesh.F(f, c));
      const Eigen::Vector3d a = mesh.V.row(mesh.F(f, (c + 1) % 3)).transpose() - p;
      const Eigen::Vector3d b = mesh.V.row(mesh.F(f, (c + 2) % 3)).transpose() - p;
      const double cross = a.cross(b).norm();
      C(f, c) = cross > 0.0 ? 0.5 * a.dot(b) / cross : 0.0;  // a degenerate face contributes nothing
    }
  return C;
}

Eigen::SparseMatrix<double> cotmatrix(const Mesh& mesh) {
  const Eigen::MatrixXd C = cotangent_half_weights(mesh);
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<size_t>(mesh.num_faces()) * 12);
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int i = mesh.F(f, (c + 1) % 3), j = mesh.F(f, (c + 2) % 3);
      const double w = C(f, c);
      t.emplace_back(i, j, w);
      t.emplace_back(j, i, w);
      t.emplace_back(i, i, -w);
      t.emplace_back(j, j, -w);
    }
  Eigen::SparseMatrix<double> L(mesh.num_vertices(), mesh.num_vertices());
  L.setFromTriplets(t.begin(), t.end());
  return L;
}

}  // namespace ratbody::geom
