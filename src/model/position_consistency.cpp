#include "ratbody/model/position_consistency.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "ratbody/error.hpp"

namespace ratbody::model {
namespace {

// m = n / √‖n‖ of the triangle (xa, xb, xc).
Eigen::Vector3d scaled_normal(const Eigen::Vector3d& xa, const Eigen::Vector3d& xb, const Eigen::Vector3d& xc) {
  const Eigen::Vector3d n = (xb - xa).cross(xc - xa);
  const double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / std::sqrt(len)) : Eigen::Vector3d::Zero();
}

}  // namespace

PositionConsistency PositionConsistency::build(const Eigen::MatrixXd& X) {
  const int N = static_cast<int>(X.rows());
  if (N < 4) throw InputError("position consistency: needs at least 4 points, has " + std::to_string(N));
  PositionConsistency pc;
  pc.neighbours.resize(N);
  pc.weights.resize(N, 3);
  pc.eta.resize(N);
  const double extent = (X.colwise().maxCoeff() - X.colwise().minCoeff()).norm();
  std::vector<int> order(N);
  for (int j = 0; j < N; ++j) {
    std::iota(order.begin(), order.end(), 0);
    auto d2 = [&](int i) { return (X.row(i) - X.row(j)).squaredNorm(); };
    std::sort(order.begin(), order.end(), [&](int a, int b) { return d2(a) != d2(b) ? d2(a) < d2(b) : a < b; });
    // The nearest other point a, the nearest b apart from a, then the nearest c that makes a triangle of
    // reasonable shape (area not tiny against its longest edge), so the normal is well defined. Points of
    // different rats may share a place on S̃: those are skipped as b and c. The shape bound is relaxed only
    // when no triangle meets it.
    const double tol = 1e-6 * extent;
    int a = order[1], b = -1, c = -1;
    for (int k = 2; k < N && b < 0; ++k)
      if ((X.row(order[k]) - X.row(a)).norm() > tol) b = order[k];
    for (double shape : {0.1, 0.01, 1e-4})
      for (int k = 2; k < N && c < 0 && b >= 0; ++k) {
        if (order[k] == b) continue;
        const Eigen::Vector3d xa = X.row(a), xb = X.row(b), xc = X.row(order[k]);
        const double area2 = (xb - xa).cross(xc - xa).norm();
        const double e = std::max({(xb - xa).norm(), (xc - xa).norm(), (xc - xb).norm()});
        if (area2 > shape * e * e && std::min((xc - xa).norm(), (xc - xb).norm()) > tol) c = order[k];
      }
    const Eigen::Vector3d xa = X.row(a), xb = X.row(b), xc = X.row(c), xj = X.row(j);
    // Solve xj = xa + u (xb − xa) + v (xc − xa) + η m in least squares (exact: the columns span R³).
    Eigen::Matrix3d A;
    A.col(0) = xb - xa;
    A.col(1) = xc - xa;
    A.col(2) = scaled_normal(xa, xb, xc);
    const Eigen::Vector3d s = A.colPivHouseholderQr().solve(xj - xa);
    pc.neighbours[j] = {a, b, c};
    pc.weights.row(j) << 1 - s(0) - s(1), s(0), s(1);
    pc.eta(j) = s(2);
  }
  return pc;
}

double PositionConsistency::loss(const Eigen::MatrixXd& x, Eigen::MatrixXd* grad) const {
  const int N = size();
  if (x.rows() != N || x.cols() != 3) throw InputError("position consistency: prediction must be " + std::to_string(N) + "x3");
  if (grad) grad->setZero(N, 3);
  double sum = 0;
  for (int j = 0; j < N; ++j) {
    const auto [a, b, c] = neighbours[j];
    const Eigen::Vector3d xa = x.row(a), xb = x.row(b), xc = x.row(c);
    const Eigen::Vector3d e1 = xb - xa, e2 = xc - xa, n = e1.cross(e2);
    const double len = n.norm();
    const Eigen::Vector3d m = len > 0 ? Eigen::Vector3d(n / std::sqrt(len)) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d r = x.row(j).transpose() - weights(j, 0) * xa - weights(j, 1) * xb - weights(j, 2) * xc - eta(j) * m;
    const double rn = r.norm();
    sum += rn;
    if (!grad || rn == 0) continue;
    const Eigen::Vector3d g = r / (rn * N);  // ∂L/∂r_j
    grad->row(j) += g.transpose();
    grad->row(a) -= weights(j, 0) * g.transpose();
    grad->row(b) -= weights(j, 1) * g.transpose();
    grad->row(c) -= weights(j, 2) * g.transpose();
    if (len > 0) {
      // ∂L/∂m = −η g;  m = n ‖n‖^(−1/2)  ⇒  ∂L/∂n = ‖n‖^(−1/2) (I − ½ n̂ n̂ᵀ) ∂L/∂m
      const Eigen::Vector3d gm = -eta(j) * g, nh = n / len;
      const Eigen::Vector3d gn = (gm - 0.5 * nh * nh.dot(gm)) / std::sqrt(len);
      // n = e1 × e2:  ∂L/∂e1 = e2 × gn,  ∂L/∂e2 = gn × e1
      const Eigen::Vector3d g1 = e2.cross(gn), g2 = gn.cross(e1);
      grad->row(b) += g1.transpose();
      grad->row(c) += g2.transpose();
      grad->row(a) -= (g1 + g2).transpose();
    }
  }
  return sum / N;
}

}  // namespace ratbody::model
