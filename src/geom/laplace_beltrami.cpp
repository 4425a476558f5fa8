#include "ratbody/geom/laplace_beltrami.hpp"

#include <Eigen/SparseCholesky>
#include <Spectra/SymGEigsShiftSolver.h>
#include <Spectra/MatOp/SparseSymMatProd.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "ratbody/error.hpp"
#include "ratbody/geom/cotmatrix.hpp"
#include "ratbody/geom/massmatrix.hpp"

namespace ratbody::geom {
namespace {

using SpMat = Eigen::SparseMatrix<double>;

// Spectra's shift-invert operator y = (K − σM)⁻¹ x with a sparse Cholesky factor of the SPD K − σM.
class ShiftInvertOp {
 public:
  using Scalar = double;
  ShiftInvertOp(const SpMat& K, const SpMat& M) : K_(K), M_(M) {}
  Eigen::Index rows() const { return K_.rows(); }
  Eigen::Index cols() const { return K_.cols(); }
  void set_shift(double sigma) {
    llt_.compute(SpMat(K_ - sigma * M_));
    if (llt_.info() != Eigen::Success) throw InputError("Laplace-Beltrami: K - sigma M is not positive definite");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    y = llt_.solve(x);
  }

 private:
  const SpMat& K_;
  const SpMat& M_;
  Eigen::SimplicialLLT<SpMat> llt_;
};

}  // namespace

LaplaceBeltramiBasis laplace_beltrami_basis(const Mesh& mesh, int k) {
  validate_mesh(mesh, "Laplace-Beltrami mesh");
  const int n = mesh.num_vertices();
  if (k < 1 || k >= n) throw InputError("Laplace-Beltrami: k = " + std::to_string(k) + " must be in [1, " + std::to_string(n) + ")");
  const SpMat K = -cotmatrix(mesh);
  const SpMat M = massmatrix(mesh);
  if (M.diagonal().minCoeff() <= 0.0) throw InputError("Laplace-Beltrami: a vertex has zero area (unreferenced vertex?)");
  // σ just below 0: a small fraction of the typical eigenvalue scale 1/(area per vertex).
  const double mean_mass = M.diagonal().mean();
  const double sigma = -1e-6 * (K.diagonal().mean() / mean_mass);

  ShiftInvertOp op(K, M);
  Spectra::SparseSymMatProd<double> Bop(M);
  const int ncv = std::min(n, std::max(2 * k + 1, k + 20));
  Spectra::SymGEigsShiftSolver<ShiftInvertOp, Spectra::SparseSymMatProd<double>, Spectra::GEigsMode::ShiftInvert> solver(
      op, Bop, k, ncv, sigma);
  solver.init();
  solver.compute(Spectra::SortRule::LargestMagn, 1000, 1e-10);
  if (solver.info() != Spectra::CompInfo::Successful)
    throw InputError("Laplace-Beltrami: the eigensolver did not converge (k = " + std::to_string(k) + ")");
  Eigen::VectorXd lambda = solver.eigenvalues();
  Eigen::MatrixXd phi = solver.eigenvectors();

  std::vector<int> order(lambda.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return lambda(a) < lambda(b); });
  LaplaceBeltramiBasis out;
  out.eigenvalues.resize(k);
  out.eigenvectors.resize(n, k);
  for (int i = 0; i < k; ++i) {
    out.eigenvalues(i) = lambda(order[i]);
    out.eigenvectors.col(i) = phi.col(order[i]);
  }
  // M-orthonormalise (modified Gram–Schmidt in ⟨a, b⟩ = aᵀ M b; Lanczos output is already close).
  const Eigen::VectorXd m = M.diagonal();
  for (int i = 0; i < k; ++i) {
    auto ci = out.eigenvectors.col(i);
    for (int j = 0; j < i; ++j) {
      const auto cj = out.eigenvectors.col(j);
      ci -= (cj.cwiseProduct(m).dot(ci)) * cj;
    }
    ci /= std::sqrt(ci.cwiseProduct(m).dot(ci));
    // Sign: positive at the first vertex where |φ| is not negligible.
    const double tol = 1e-3 * ci.cwiseAbs().maxCoeff();
    for (int v = 0; v < n; ++v)
      if (std::abs(ci(v)) >= tol) {
        if (ci(v) < 0) ci = -ci;
        break;
      }
  }
  return out;
}

Eigen::MatrixXd interpolate_on_surface(const Eigen::MatrixXd& per_vertex, const Eigen::MatrixXi& F,
                                       const std::vector<SurfacePoint>& points) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(points.size()), per_vertex.cols());
  for (size_t r = 0; r < points.size(); ++r) {
    const auto& p = points[r];
    if (p.face < 0 || p.face >= F.rows()) throw InputError("interpolate_on_surface: point " + std::to_string(r) + " has face out of range");
    out.row(r) = p.bary(0) * per_vertex.row(F(p.face, 0)) + p.bary(1) * per_vertex.row(F(p.face, 1)) +
                 p.bary(2) * per_vertex.row(F(p.face, 2));
  }
  return out;
}

}  // namespace ratbody::geom
