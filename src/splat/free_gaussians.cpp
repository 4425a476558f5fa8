// Free 3D Gaussians (include/ratbody/splat/free_gaussians.hpp).
#include "ratbody/splat/free_gaussians.hpp"

#include <Eigen/Geometry>

#include "ratbody/error.hpp"
#include "ratbody/splat/ply.hpp"
#include "splat/gaussian_math.hpp"

namespace ratbody::splat {

void validate_free(const FreeGaussians& g) {
  const Eigen::Index n = g.means.rows();
  auto check = [&](const std::string& f, Eigen::Index rows, Eigen::Index cols, Eigen::Index want, bool finite) {
    if (rows != n || cols != want)
      throw InputError("free Gaussians: " + f + " is " + std::to_string(rows) + "x" + std::to_string(cols) + ", expected " +
                       std::to_string(n) + "x" + std::to_string(want));
    if (!finite) throw InputError("free Gaussians: " + f + " has a value that is not finite");
  };
  check("means", g.means.rows(), g.means.cols(), 3, g.means.allFinite());
  check("log_scale", g.log_scale.rows(), g.log_scale.cols(), 3, g.log_scale.allFinite());
  check("rotation", g.rotation.rows(), g.rotation.cols(), 4, g.rotation.allFinite());
  check("opacity", g.opacity.rows(), 1, 1, g.opacity.allFinite());
  check("colour", g.colour.rows(), g.colour.cols(), 3, g.colour.allFinite());
  if (g.sh1.size() > 0 || g.sh1.cols() > 0) check("sh1", g.sh1.rows(), g.sh1.cols(), 9, g.sh1.allFinite());
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(g.rotation.row(i).norm() > 1e-12)) throw InputError("free Gaussians: rotation of Gaussian " + std::to_string(i) + " is zero");
}

WorldGaussians free_world(const FreeGaussians& g) {
  validate_free(g);
  const int n = g.size();
  WorldGaussians w;
  w.means = g.means;
  w.colour = g.colour;
  w.sh1 = g.sh1;
  w.covs.resize(n, 6);
  w.opacity.resize(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector4d q = g.rotation.row(i).transpose() / g.rotation.row(i).norm();
    const Eigen::Matrix3d M = detail::quat_matrix(q) * g.log_scale.row(i).array().exp().matrix().asDiagonal();
    const Eigen::Matrix3d S = M * M.transpose();
    w.covs.row(i) << S(0, 0), S(0, 1), S(0, 2), S(1, 1), S(1, 2), S(2, 2);
    w.opacity[i] = detail::sigmoid(g.opacity[i]);
  }
  return w;
}

FreeGaussians free_backward(const FreeGaussians& g, const WorldGradients& grad) {
  validate_free(g);
  const int n = g.size();
  if (grad.means.rows() != n || grad.covs.rows() != n || grad.opacity.rows() != n || grad.colour.rows() != n ||
      grad.means.cols() != 3 || grad.covs.cols() != 6 || grad.colour.cols() != 3)
    throw InputError("free Gaussians: the gradient's shapes do not match the " + std::to_string(n) + " Gaussians");
  const bool sh = g.sh1.size() > 0 || g.sh1.cols() > 0;
  if (sh && (grad.sh1.rows() != n || grad.sh1.cols() != 9))
    throw InputError("free Gaussians: the gradient has no sh1 of " + std::to_string(n) + "x9");
  FreeGaussians r;
  r.means = grad.means;
  r.colour = grad.colour;
  if (sh) r.sh1 = grad.sh1;
  r.log_scale.resize(n, 3);
  r.rotation.resize(n, 4);
  r.opacity.resize(n);
  for (int i = 0; i < n; ++i) {
    const double qn = g.rotation.row(i).norm();
    const Eigen::Vector4d q = g.rotation.row(i).transpose() / qn;
    const Eigen::Matrix3d R = detail::quat_matrix(q);
    const Eigen::Vector3d s = g.log_scale.row(i).array().exp();
    const Eigen::Matrix3d M = R * s.asDiagonal();
    const Eigen::Matrix3d GM = 2.0 * detail::symmetric_grad(grad.covs.row(i)) * M;
    for (int j = 0; j < 3; ++j) r.log_scale(i, j) = GM.col(j).dot(R.col(j)) * s[j];
    const Eigen::Vector4d gq = detail::quat_matrix_backward(q, GM * s.asDiagonal());
    r.rotation.row(i) = ((gq - q * q.dot(gq)) / qn).transpose();
    const double a = detail::sigmoid(g.opacity[i]);
    r.opacity[i] = grad.opacity[i] * a * (1 - a);
  }
  return r;
}

FreeGaussians free_from_binding(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const BoundGaussians& g,
                                const Eigen::VectorXd& pose) {
  const PlyGaussians p = ply_gaussians(V, F, g, pose);
  return {p.means, p.log_scale, p.rotation, p.opacity, p.colour, p.sh1};
}

FreeGaussians select(const FreeGaussians& g, const std::vector<int>& keep) {
  const int m = static_cast<int>(keep.size());
  FreeGaussians r;
  r.means.resize(m, 3);
  r.log_scale.resize(m, 3);
  r.rotation.resize(m, 4);
  r.opacity.resize(m);
  r.colour.resize(m, 3);
  const bool sh = g.sh1.size() > 0 || g.sh1.cols() > 0;
  if (sh) r.sh1.resize(m, 9);
  for (int j = 0; j < m; ++j) {
    const int i = keep[j];
    if (i < 0 || i >= g.size()) throw InputError("free Gaussians: select index " + std::to_string(i) + " out of range");
    if (sh) r.sh1.row(j) = g.sh1.row(i);
    r.means.row(j) = g.means.row(i);
    r.log_scale.row(j) = g.log_scale.row(i);
    r.rotation.row(j) = g.rotation.row(i);
    r.opacity[j] = g.opacity[i];
    r.colour.row(j) = g.colour.row(i);
  }
  return r;
}

}  // namespace ratbody::splat
