#include "ratbody/geom/mesh.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "ratbody/error.hpp"

namespace ratbody::geom {

Eigen::Vector3d surface_point_position(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const SurfacePoint& p) {
  const Eigen::Vector3i f = F.row(p.face);
  return p.bary(0) * V.row(f(0)).transpose() + p.bary(1) * V.row(f(1)).transpose() +
         p.bary(2) * V.row(f(2)).transpose();
}

double bounding_box_diagonal(const Eigen::MatrixXd& V) {
  if (V.rows() == 0) return 0.0;
  return (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
}

double surface_area(const Mesh& mesh) {
  double area = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

void validate_mesh(const Mesh& mesh, const std::string& what) {
  if (mesh.V.cols() != 3 || mesh.F.cols() != 3) throw InputError(what + ": V and F must have 3 columns");
  for (int v = 0; v < mesh.num_vertices(); ++v)
    if (!mesh.V.row(v).allFinite()) throw InputError(what + ": vertex " + std::to_string(v) + " is not finite");
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c)
      if (mesh.F(f, c) < 0 || mesh.F(f, c) >= mesh.num_vertices())
        throw InputError(what + ": face " + std::to_string(f) + " indexes vertex " + std::to_string(mesh.F(f, c)) +
                         " of " + std::to_string(mesh.num_vertices()));
    if (mesh.F(f, 0) == mesh.F(f, 1) || mesh.F(f, 1) == mesh.F(f, 2) || mesh.F(f, 0) == mesh.F(f, 2))
      throw InputError(what + ": face " + std::to_string(f) + " repeats a vertex");
  }
}

}  // namespace ratbody::geom
