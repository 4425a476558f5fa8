#include "geom/arap_steps.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>

namespace ratbody::geom::detail {
namespace {

// The rotation nearest C in the sense of argmax tr(Rᵀ C): for C = U Σ Vᵀ, R = U diag(1, 1, det(U Vᵀ)) Vᵀ (the
// smallest singular direction flipped when U Vᵀ is a reflection). Σ and V come from the closed-form eigen solver
// of CᵀC, and U's two largest columns from C V; where CᵀC's two largest eigenvalues are not well above zero
// (a ring collapsed onto a line or a point) the eigenvectors lose accuracy and Eigen's Jacobi SVD decides.
// The closed form is what keeps this step as fast as the shaders' reference, whose polar3 does fixed Jacobi sweeps.
Eigen::Matrix3d closest_rotation(const Eigen::Matrix3d& C) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(C.transpose() * C);  // eigenvalues ascending
  const Eigen::Vector3d& l = eig.eigenvalues();
  if (!(l(1) > 1e-10 * l(2))) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d U = svd.matrixU();
    const Eigen::Matrix3d& V = svd.matrixV();
    if ((U * V.transpose()).determinant() < 0.0) U.col(2) = -U.col(2);
    return U * V.transpose();  // C = 0 gives the identity
  }
  const Eigen::Matrix3d& V = eig.eigenvectors();
  const Eigen::Vector3d u2 = (C * V.col(2)).normalized();
  const Eigen::Vector3d u1 = (C * V.col(1) - u2.dot(C * V.col(1)) * u2).normalized();
  // The third column makes det U = det V, so det R = +1: the flip of the smallest direction when C's is < 0.
  const Eigen::Vector3d u0 = (V.determinant() < 0.0 ? -1.0 : 1.0) * u1.cross(u2);
  return u0 * V.col(0).transpose() + u1 * V.col(1).transpose() + u2 * V.col(2).transpose();
}

}  // namespace

ArapSteps::ArapSteps(const Mesh& rest) : n_(rest.num_vertices()), F_(rest.F) {
  const int m = rest.num_faces();
  edges_.resize(3 * static_cast<size_t>(m));
  std::vector<std::vector<int>> faces_of(n_);  // ascending face ids: a fixed summation order
  for (int f = 0; f < m; ++f)
    for (int c = 0; c < 3; ++c) {
      const int k = F_(f, c), i = F_(f, (c + 1) % 3), j = F_(f, (c + 2) % 3);
      const Eigen::Vector3d a = rest.V.row(i) - rest.V.row(k), b = rest.V.row(j) - rest.V.row(k);
      const double sine = a.cross(b).norm();
      Edge& e = edges_[3 * f + c];
      e.i = i;
      e.j = j;
      e.w = sine > 0.0 ? a.dot(b) / sine / 6.0 : 0.0;
      e.rest = rest.V.row(i) - rest.V.row(j);
      faces_of[k].push_back(f);
    }
  ring_offset_.assign(1, 0);
  std::vector<RingEntry> entries;
  for (int k = 0; k < n_; ++k) {
    entries.clear();
    auto entry = [&](int j) -> RingEntry& {
      for (RingEntry& r : entries)
        if (r.j == j) return r;
      entries.push_back(RingEntry{j});
      return entries.back();
    };
    for (const int f : faces_of[k]) {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();  // s_fk
      for (int c = 0; c < 3; ++c) {
        const Edge& e = edges_[3 * f + c];
        entry(e.i).a += e.w * e.rest;
        entry(e.j).a -= e.w * e.rest;
        if (e.i == k) s += e.w * e.rest;
        else if (e.j == k) s -= e.w * e.rest;  // the edge opposite k's own corner has neither end at k
      }
      for (int c = 0; c < 3; ++c) entry(F_(f, c)).g += s;
    }
    std::sort(entries.begin(), entries.end(), [](const RingEntry& x, const RingEntry& y) { return x.j < y.j; });
    ring_.insert(ring_.end(), entries.begin(), entries.end());
    ring_offset_.push_back(static_cast<int>(ring_.size()));
  }
}

void ArapSteps::rotations(const Eigen::Ref<const Eigen::MatrixXd>& U, Eigen::Matrix3d* R) const {
  for (int k = 0; k < n_; ++k) {
    const Eigen::RowVector3d uk = U.row(k);
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (int e = ring_offset_[k]; e < ring_offset_[k + 1]; ++e) {
      const RingEntry& r = ring_[e];
      C.noalias() += (U.row(r.j) - uk).transpose() * r.a.transpose();
    }
    R[k] = closest_rotation(C);
  }
}

void ArapSteps::rhs(const Eigen::Matrix3d* R, Eigen::Ref<Eigen::MatrixXd> b) const {
  for (int k = 0; k < n_; ++k) {
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (int e = ring_offset_[k]; e < ring_offset_[k + 1]; ++e) acc.noalias() += R[ring_[e].j] * ring_[e].g;
    b.row(k) = acc.transpose();
  }
}

double ArapSteps::energy(const Eigen::Ref<const Eigen::MatrixXd>& U, const Eigen::Matrix3d* R) const {
  double E = 0.0;
  for (int f = 0; f < F_.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const Edge& e = edges_[3 * f + c];
      const Eigen::Vector3d d = (U.row(e.i) - U.row(e.j)).transpose();
      for (int a = 0; a < 3; ++a) E += e.w * (d - R[F_(f, a)] * e.rest).squaredNorm();
    }
  return E;
}

}  // namespace ratbody::geom::detail
