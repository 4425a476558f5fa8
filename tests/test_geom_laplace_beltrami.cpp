// Laplace–Beltrami eigenpairs: the sphere's spectrum l(l+1)/r² with multiplicities 1, 3, 5, 7; M-orthonormal
// eigenvectors; scaling; the sign convention; interpolation on faces.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Sparse>

#include "ratbody/error.hpp"
#include "ratbody/geom/cotmatrix.hpp"
#include "ratbody/geom/laplace_beltrami.hpp"
#include "ratbody/geom/massmatrix.hpp"
#include "ratbody/geom/primitives.hpp"

using namespace ratbody;
using namespace ratbody::geom;

TEST(GeomLaplaceBeltrami, IcosphereSpectrumAndMultiplicities) {
  const double r = 20.0;
  const Mesh m = icosphere(4, r);  // 2562 vertices
  const LaplaceBeltramiBasis basis = laplace_beltrami_basis(m, 25);
  ASSERT_EQ(basis.eigenvalues.size(), 25);
  EXPECT_NEAR(basis.eigenvalues(0), 0.0, 1e-9);
  int index = 1;
  for (int l = 1; l <= 4; ++l) {
    const double exact = l * (l + 1) / (r * r);
    for (int k = 0; k < 2 * l + 1; ++k, ++index)
      EXPECT_NEAR(basis.eigenvalues(index), exact, 0.01 * exact) << "l = " << l << ", index " << index;
  }
  // The spectrum separates the bands: the last of one band is well below the first of the next.
  EXPECT_LT(basis.eigenvalues(3) * 1.5, basis.eigenvalues(4));
  EXPECT_LT(basis.eigenvalues(8) * 1.3, basis.eigenvalues(9));
  // The l = 1 eigenfunctions are linear functions (x, y, z): their span contains the coordinates.
  const Eigen::MatrixXd P = basis.eigenvectors.middleCols(1, 3);
  const Eigen::VectorXd mass = massmatrix(m).diagonal();
  for (int d = 0; d < 3; ++d) {
    const Eigen::VectorXd x = m.V.col(d);
    const Eigen::VectorXd proj = P * (P.transpose() * mass.asDiagonal() * x);
    EXPECT_LT((x - proj).norm(), 1e-3 * x.norm());
  }
}

TEST(GeomLaplaceBeltrami, EigenpairsSatisfyTheEquationAndAreMOrthonormal) {
  const Mesh m = bar(12, 3, 3, Eigen::Vector3d(60, 15, 15));
  const LaplaceBeltramiBasis basis = laplace_beltrami_basis(m, 32);
  const Eigen::SparseMatrix<double> K = -cotmatrix(m), M = massmatrix(m);
  const Eigen::MatrixXd& Phi = basis.eigenvectors;
  const Eigen::MatrixXd G = Phi.transpose() * M * Phi;
  EXPECT_LT((G - Eigen::MatrixXd::Identity(32, 32)).cwiseAbs().maxCoeff(), 1e-10);
  for (int i = 0; i < 32; ++i) {
    const Eigen::VectorXd res = K * Phi.col(i) - basis.eigenvalues(i) * (M * Phi.col(i));
    EXPECT_LT(res.norm(), 1e-7 * (K * Phi.col(i)).norm() + 1e-12) << i;
    if (i > 0) EXPECT_GE(basis.eigenvalues(i), basis.eigenvalues(i - 1));
  }
  // φ_0 is the constant 1/√area (positive by the sign convention).
  const double area = surface_area(m);
  EXPECT_LT((Phi.col(0).array() - 1 / std::sqrt(area)).abs().maxCoeff(), 1e-8);
}

TEST(GeomLaplaceBeltrami, ScalingBySDividesEigenvaluesBySSquaredAndKeepsSigns) {
  const Mesh m = bar(10, 3, 2, Eigen::Vector3d(50, 12, 9));
  Mesh big = m;
  const double s = 3.5;
  big.V *= s;
  const LaplaceBeltramiBasis a = laplace_beltrami_basis(m, 12), b = laplace_beltrami_basis(big, 12);
  for (int i = 1; i < 12; ++i) EXPECT_NEAR(b.eigenvalues(i) * s * s, a.eigenvalues(i), 1e-8 * a.eigenvalues(i));
  // M scales by s², so M-normalised eigenvectors scale by 1/s; simple eigenvalues keep the sign convention.
  for (int i : {0, 1}) EXPECT_LT((b.eigenvectors.col(i) * s - a.eigenvectors.col(i)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(GeomLaplaceBeltrami, SignConventionAndDeterminism) {
  const Mesh m = bar(9, 2, 2, Eigen::Vector3d(40, 10, 10));
  const LaplaceBeltramiBasis a = laplace_beltrami_basis(m, 8), b = laplace_beltrami_basis(m, 8);
  EXPECT_EQ(a.eigenvalues, b.eigenvalues);
  EXPECT_EQ(a.eigenvectors, b.eigenvectors);
  for (int i = 0; i < 8; ++i) {
    const auto c = a.eigenvectors.col(i);
    const double tol = 1e-3 * c.cwiseAbs().maxCoeff();
    for (int v = 0; v < m.num_vertices(); ++v)
      if (std::abs(c(v)) >= tol) {
        EXPECT_GT(c(v), 0) << "eigenvector " << i;
        break;
      }
  }
}

TEST(GeomLaplaceBeltrami, InterpolationOnFaces) {
  const Mesh m = icosphere(2, 5.0);
  const LaplaceBeltramiBasis basis = laplace_beltrami_basis(m, 4);
  std::vector<SurfacePoint> pts = {{0, Eigen::Vector3d(1, 0, 0)}, {7, Eigen::Vector3d(0.2, 0.3, 0.5)}};
  const Eigen::MatrixXd c = interpolate_on_surface(basis.eigenvectors, m.F, pts);
  EXPECT_EQ(c.row(0), basis.eigenvectors.row(m.F(0, 0)));
  const Eigen::RowVectorXd expect = 0.2 * basis.eigenvectors.row(m.F(7, 0)) + 0.3 * basis.eigenvectors.row(m.F(7, 1)) +
                                    0.5 * basis.eigenvectors.row(m.F(7, 2));
  EXPECT_LT((c.row(1) - expect).norm(), 1e-15);
  EXPECT_THROW(interpolate_on_surface(basis.eigenvectors, m.F, {{m.num_faces(), Eigen::Vector3d(1, 0, 0)}}), InputError);
  EXPECT_THROW(laplace_beltrami_basis(m, 0), InputError);
}

TEST(GeomLaplaceBeltrami, TwoComponentsGiveTwoZeroEigenvalues) {
  const Mesh a = icosphere(2, 5.0);
  Mesh m = a;
  m.V.conservativeResize(2 * a.num_vertices(), 3);
  m.V.bottomRows(a.num_vertices()) = (a.V * 2.0).rowwise() + Eigen::RowVector3d(30, 0, 0);
  m.F.conservativeResize(2 * a.num_faces(), 3);
  m.F.bottomRows(a.num_faces()) = a.F.array() + a.num_vertices();
  const LaplaceBeltramiBasis basis = laplace_beltrami_basis(m, 8);
  EXPECT_NEAR(basis.eigenvalues(0), 0.0, 1e-9);
  EXPECT_NEAR(basis.eigenvalues(1), 0.0, 1e-9);
  EXPECT_GT(basis.eigenvalues(2), 1e-3);
  // The bigger sphere (radius 10) comes first: l = 1 there is 2/100, below the small sphere's 2/25.
  for (int i = 2; i < 5; ++i) EXPECT_NEAR(basis.eigenvalues(i), 2.0 / 100, 0.01 * 2.0 / 100);
  const Eigen::MatrixXd G = basis.eigenvectors.transpose() * massmatrix(m) * basis.eigenvectors;
  EXPECT_LT((G - Eigen::MatrixXd::Identity(8, 8)).cwiseAbs().maxCoeff(), 1e-10);
}
