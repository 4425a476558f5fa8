// Internal to src/splat: the small pieces of Gaussian algebra the binding and the free Gaussians share.
#pragma once
#include <Eigen/Core>
#include <cmath>

namespace ratbody::splat::detail {

// Rotation matrix of a unit quaternion q = (w, x, y, z).
inline Eigen::Matrix3d quat_matrix(const Eigen::Vector4d& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  Eigen::Matrix3d R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

// d loss / d q for R = quat_matrix(q), given G = d loss / d R.
inline Eigen::Vector4d quat_matrix_backward(const Eigen::Vector4d& q, const Eigen::Matrix3d& G) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  Eigen::Vector4d g;
  g[0] = 2 * (-z * G(0, 1) + y * G(0, 2) + z * G(1, 0) - x * G(1, 2) - y * G(2, 0) + x * G(2, 1));
  g[1] = 2 * (y * G(0, 1) + z * G(0, 2) + y * G(1, 0) - 2 * x * G(1, 1) - w * G(1, 2) + z * G(2, 0) + w * G(2, 1) -
              2 * x * G(2, 2));
  g[2] = 2 * (-2 * y * G(0, 0) + x * G(0, 1) + w * G(0, 2) + x * G(1, 0) + z * G(1, 2) - w * G(2, 0) + z * G(2, 1) -
              2 * y * G(2, 2));
  g[3] = 2 * (-2 * z * G(0, 0) - w * G(0, 1) + x * G(0, 2) + w * G(1, 0) - 2 * z * G(1, 1) + y * G(1, 2) +
              x * G(2, 0) + y * G(2, 1));
  return g;
}

// The symmetric matrix G_Σ with tr(G_Σᵀ dΣ) = Σ_k g6_k dΣ6_k for the upper-triangle layout xx xy xz yy yz zz.
template <class Row>
Eigen::Matrix3d symmetric_grad(const Row& c6) {
  Eigen::Matrix3d GS;
  GS << c6[0], 0.5 * c6[1], 0.5 * c6[2], 0.5 * c6[1], c6[3], 0.5 * c6[4], 0.5 * c6[2], 0.5 * c6[4], c6[5];
  return GS;
}

inline double sigmoid(double x) { return x >= 0 ? 1 / (1 + std::exp(-x)) : std::exp(x) / (1 + std::exp(x)); }

}  // namespace ratbody::splat::detail
