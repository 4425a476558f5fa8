#include "ratbody/geom/massmatrix.hpp"

#include <Eigen/Geometry>
#include <vector>

namespace ratbody::geom {

Eigen::SparseMatrix<double> massmatrix(const Mesh& mesh) {
  Eigen::VectorXd m = Eigen::VectorXd::Zero(mesh.num_vertices());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Vector3d p[3];
    for (int c = 0; c < 3; ++c) p[c] = mesh.V.row(mesh.F(f, c));
    const double area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
    if (area <= 0.0) continue;
    double cot[3], len2[3];  // cot of the angle at corner c; squared length of the edge opposite corner c
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d a = p[(c + 1) % 3] - p[c], b = p[(c + 2) % 3] - p[c];
      cot[c] = a.dot(b) / a.cross(b).norm();
      len2[c] = (p[(c + 2) % 3] - p[(c + 1) % 3]).squaredNorm();
    }
    int obtuse = -1;
    for (int c = 0; c < 3; ++c)
      if (cot[c] < 0.0) obtuse = c;
    for (int c = 0; c < 3; ++c) {
      const int j = (c + 1) % 3, k = (c + 2) % 3;
      double share;
      if (obtuse < 0)
        share = (len2[k] * cot[k] + len2[j] * cot[j]) / 8.0;  // edge c–j is opposite k, edge c–k opposite j
      else
        share = obtuse == c ? area / 2.0 : area / 4.0;
      m(mesh.F(f, c)) += share;
    }
  }
  Eigen::SparseMatrix<double> M(mesh.num_vertices(), mesh.num_vertices());
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < mesh.num_vertices(); ++i) t.emplace_back(i, i, m(i));
  M.setFromTriplets(t.begin(), t.end());
  return M;
}

}  // namespace ratbody::geom
