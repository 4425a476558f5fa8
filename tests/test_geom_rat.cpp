// The geometry on the welded dm_control rat skin (read by the simulator's reader, src/sim/skin.hpp): the
// Laplace–Beltrami basis and ARAP to ten keypoints, with the reference's timing printed.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/Sparse>
#include <chrono>
#include <cstdio>

#include "ratbody/geom/arap.hpp"
#include "ratbody/geom/closest_point.hpp"
#include "ratbody/geom/cotmatrix.hpp"
#include "ratbody/geom/laplace_beltrami.hpp"
#include "ratbody/geom/massmatrix.hpp"
#include "support/welded_rat.hpp"

using namespace ratbody;
using namespace ratbody::geom;

namespace {

using test::rat_keypoints;
using test::welded_rat;

// Rearing by `deg`: the first seven keypoints turn nose-up about the hip axis.
Eigen::MatrixXd rearing_targets(const Mesh& m, const std::vector<SurfacePoint>& kp, double deg) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-deg * 3.14159265358979 / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d pivot(-40, 0, 70);
  Eigen::MatrixXd T(static_cast<Eigen::Index>(kp.size()), 3);
  for (size_t k = 0; k < kp.size(); ++k) {
    const Eigen::Vector3d p = surface_point_position(m.V, m.F, kp[k]);
    T.row(k) = (k <= 6 ? Eigen::Vector3d(R * (p - pivot) + pivot) : p).transpose();
  }
  return T;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST(GeomRat, LaplacianMassAndEigenbasis) {
  const Mesh m = welded_rat();
  ASSERT_EQ(m.num_vertices(), 5376);
  const Eigen::SparseMatrix<double> L = cotmatrix(m), M = massmatrix(m);
  EXPECT_LT((L - Eigen::SparseMatrix<double>(L.transpose())).norm(), 1e-12 * L.norm());
  EXPECT_LT((L * Eigen::VectorXd::Ones(m.num_vertices())).cwiseAbs().maxCoeff(), 1e-10 * L.norm());
  EXPECT_NEAR(M.diagonal().sum(), surface_area(m), 1e-9 * surface_area(m));
  const auto t0 = std::chrono::steady_clock::now();
  const LaplaceBeltramiBasis lb = laplace_beltrami_basis(m, 32);
  std::printf("rat: 32 Laplace-Beltrami eigenpairs in %.0f ms; lambda_1 = %.3g /mm^2\n", ms_since(t0), lb.eigenvalues(1));
  const Eigen::MatrixXd G = lb.eigenvectors.transpose() * M * lb.eigenvectors;
  EXPECT_LT((G - Eigen::MatrixXd::Identity(32, 32)).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_NEAR(lb.eigenvalues(0), 0.0, 1e-9);
  EXPECT_GT(lb.eigenvalues(1), 1e-6);  // one connected component
  for (int i = 0; i < 32; ++i) {
    const Eigen::VectorXd r = -L * lb.eigenvectors.col(i) - lb.eigenvalues(i) * (M * lb.eigenvectors.col(i));
    EXPECT_LT(r.norm(), 1e-7 * (L * lb.eigenvectors.col(i)).norm() + 1e-12) << i;
  }
}

TEST(GeomRat, ArapToTenKeypointsBatchedAndTimed) {
  const Mesh m = welded_rat();
  const double diag = bounding_box_diagonal(m.V);
  ArapConstraints cons;
  cons.hard = rat_keypoints(m);
  auto t0 = std::chrono::steady_clock::now();
  const Arap arap(m, cons);
  const double factor_ms = ms_since(t0);
  const ArapFrame frame{rearing_targets(m, cons.hard, 45), {}};
  Eigen::MatrixXd U = arap.solve(frame, 1);
  double e = arap.energy(U, frame);
  for (int it = 1; it < 10; ++it) {
    U = arap.solve(frame, 1, U);
    const double next = arap.energy(U, frame);
    EXPECT_LE(next, e * (1 + 1e-12)) << it;
    e = next;
  }
  for (size_t k = 0; k < cons.hard.size(); ++k)
    EXPECT_LT((surface_point_position(U, m.F, cons.hard[k]) - frame.hard_targets.row(k).transpose()).norm(), 1e-5 * diag);
  // B = 8 frames of different rearing angles, 10 iterations each, against per-frame solves.
  std::vector<ArapFrame> frames;
  for (int b = 0; b < 8; ++b) frames.push_back({rearing_targets(m, cons.hard, 8.0 * b), {}});
  t0 = std::chrono::steady_clock::now();
  const auto batch = arap.solve(frames, 10);
  const double batch_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  for (int b : {0, 5}) EXPECT_LT((batch[b] - arap.solve(frames[b], 10)).rowwise().norm().maxCoeff(), 1e-9 * diag) << b;
  const double single_ms = ms_since(t0) / 2;
  std::printf("rat ARAP reference, %d vertices, 10 hard keypoints: factor %.0f ms; B = 1: %.2f ms/iteration; "
              "B = 8: %.2f ms/iteration/frame (%.1f frames/s at 10 iterations)\n",
              m.num_vertices(), factor_ms, single_ms / 10, batch_ms / 80, 8 / (batch_ms / 1000));
}
