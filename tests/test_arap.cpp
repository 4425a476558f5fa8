// ARAP (geom::Arap, its own local step and right-hand side, held against kernels_ref/arap_local, arap_rhs): fixed points, monotone energy, exact hard
// constraints, batches, soft constraints, warm start, the gradient of the energy, bad input.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

#include "kernels_ref/arap_local.hpp"
#include "kernels_ref/arap_rhs.hpp"
#include "kernels_ref/arap_topology.hpp"
#include "ratbody/error.hpp"
#include "ratbody/geom/arap.hpp"
#include "ratbody/geom/cotmatrix.hpp"
#include "ratbody/geom/primitives.hpp"
#include "support/surface_points.hpp"

using namespace ratbody;
using namespace ratbody::geom;
using ratbody::test::positions;
using ratbody::test::random_surface_points;

namespace {

// Points near the two ends of a bar along x (at the vertices' own places: face corners).
std::vector<SurfacePoint> end_points(const Mesh& m, double x0, double x1) {
  std::vector<SurfacePoint> out;
  std::vector<bool> used(m.num_vertices(), false);
  for (int f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = m.F(f, c);
      if (used[v]) continue;
      if (m.V(v, 0) <= x0 || m.V(v, 0) >= x1) {
        used[v] = true;
        Eigen::Vector3d b = Eigen::Vector3d::Zero();
        b(c) = 1;
        out.push_back({f, b});
      }
    }
  return out;
}

// A bend of the bar: the far end rotated by `angle` about the y axis through (length, *, 0) and lifted.
Eigen::Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

double max_row_distance(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) { return (A - B).rowwise().norm().maxCoeff(); }

struct BentBar {
  Mesh mesh = bar(16, 3, 3, Eigen::Vector3d(80, 15, 15));
  std::vector<SurfacePoint> hard = end_points(mesh, 0.1, 79.9);
  Eigen::MatrixXd targets(double angle) const {
    Eigen::MatrixXd T = positions(mesh.V, mesh.F, hard);
    const Eigen::Vector3d pivot(80, 7.5, 7.5);
    for (Eigen::Index i = 0; i < T.rows(); ++i)
      if (T(i, 0) > 40) T.row(i) = (rot_y(angle) * (T.row(i).transpose() - pivot) + pivot + Eigen::Vector3d(0, 0, 20)).transpose();
    return T;
  }
};

}  // namespace

TEST(Arap, RestPoseTranslationAndRigidMotionAreFixedPoints) {
  const Mesh m = icosphere(2, 10.0);
  const double diag = bounding_box_diagonal(m.V);
  ArapConstraints cons;
  cons.hard = random_surface_points(m, 5, 1);
  const Arap arap(m, cons);
  const Eigen::MatrixXd P = positions(m.V, m.F, cons.hard);

  const Eigen::MatrixXd rest = arap.solve(ArapFrame{P, {}}, 5);
  EXPECT_LT(max_row_distance(rest, m.V), 1e-10 * diag);

  const Eigen::RowVector3d t(3, -40, 7);
  for (int it : {1, 5}) {  // from the rest pose: one iteration already reaches the translation
    const Eigen::MatrixXd moved = arap.solve(ArapFrame{P.rowwise() + t, {}}, it);
    EXPECT_LT(max_row_distance(moved, m.V.rowwise() + t), 1e-10 * diag) << it;
  }

  const Eigen::Matrix3d Q = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  const Eigen::MatrixXd rigid = (m.V * Q.transpose()).rowwise() + t;
  const Eigen::MatrixXd Prigid = (P * Q.transpose()).rowwise() + t;
  const Eigen::MatrixXd out = arap.solve(ArapFrame{Prigid, {}}, 5, rigid);
  EXPECT_LT(max_row_distance(out, rigid), 1e-10 * diag);
  EXPECT_LT(arap.energy(rigid, ArapFrame{Prigid, {}}), 1e-18 * diag * diag);
}

TEST(Arap, EnergyNeverIncreasesAndHardConstraintsHold) {
  const BentBar b;
  const double diag = bounding_box_diagonal(b.mesh.V);
  ArapConstraints cons;
  cons.hard = b.hard;
  const Arap arap(b.mesh, cons);
  const ArapFrame frame{b.targets(1.2), {}};
  // From the first iterate on (the rest pose has energy 0 but violates the constraints) E can only go down.
  Eigen::MatrixXd U = arap.solve(frame, 1);
  double prev = arap.energy(U, frame);
  for (int it = 1; it < 40; ++it) {
    U = arap.solve(frame, 1, U);  // one local/global iteration, warm-started from the last
    const double e = arap.energy(U, frame);
    EXPECT_LE(e, prev * (1 + 1e-12) + 1e-12) << "iteration " << it;
    prev = e;
    EXPECT_LT(max_row_distance(positions(U, b.mesh.F, cons.hard), frame.hard_targets), 1e-5 * diag);
  }
  EXPECT_GT(prev, 0);
  // Warm start: 40 single iterations equal one call with 40.
  EXPECT_LT(max_row_distance(arap.solve(frame, 40), U), 1e-9 * diag);
}

TEST(Arap, HardConstraintsAtInteriorFacePointsHoldExactly) {
  const Mesh m = icosphere(3, 25.0);
  const double diag = bounding_box_diagonal(m.V);
  ArapConstraints cons;
  cons.hard = random_surface_points(m, 10, 2);  // like 10 keypoints, not at vertices
  const Arap arap(m, cons);
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0, 4);
  Eigen::MatrixXd T = positions(m.V, m.F, cons.hard);
  for (auto& x : T.reshaped()) x += g(rng);
  const Eigen::MatrixXd U = arap.solve(ArapFrame{T, {}}, 10);
  EXPECT_LT(max_row_distance(positions(U, m.F, cons.hard), T), 1e-5 * diag);
  EXPECT_LT(max_row_distance(positions(U, m.F, cons.hard), T), 1e-9 * diag);  // in fact to rounding
}

TEST(Arap, BatchEqualsPerFrameAndPermutingFramesPermutesOutputs) {
  const BentBar b;
  const double diag = bounding_box_diagonal(b.mesh.V);
  ArapConstraints cons;
  cons.hard = b.hard;
  cons.soft = random_surface_points(b.mesh, 6, 4);
  cons.soft_weights = {1, 2, 0.5, 10, 0, 3};
  const Arap arap(b.mesh, cons);
  const int B = 6;
  std::vector<ArapFrame> frames;
  std::vector<Eigen::MatrixXd> inits;
  for (int f = 0; f < B; ++f) {
    Eigen::MatrixXd S = positions(b.mesh.V, b.mesh.F, cons.soft);
    S.col(2).array() += 2.0 * f;
    frames.push_back({b.targets(0.2 * f), S});
    inits.push_back(b.mesh.V * (1.0 + 0.01 * f));
  }
  const auto batch = arap.solve(frames, 6, inits);
  for (int f = 0; f < B; ++f) EXPECT_LT(max_row_distance(batch[f], arap.solve(frames[f], 6, inits[f])), 1e-10 * diag) << f;
  std::vector<int> perm(B);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(5));
  std::vector<ArapFrame> pf;
  std::vector<Eigen::MatrixXd> pi;
  for (int f = 0; f < B; ++f) pf.push_back(frames[perm[f]]), pi.push_back(inits[perm[f]]);
  const auto permuted = arap.solve(pf, 6, pi);
  for (int f = 0; f < B; ++f) EXPECT_LT(max_row_distance(permuted[f], batch[perm[f]]), 1e-10 * diag) << f;
  // Run to run the same batch gives bitwise the same result.
  const auto again = arap.solve(frames, 6, inits);
  for (int f = 0; f < B; ++f) EXPECT_EQ(again[f], batch[f]) << f;
}

TEST(Arap, SoftWeightZeroIsUnconstrainedAndLargeWeightApproachesHard) {
  const BentBar b;
  const double diag = bounding_box_diagonal(b.mesh.V);
  // Hard: the near end only. Extra: the far end, as hard or as soft with growing weight.
  std::vector<SurfacePoint> near, far;
  for (const auto& p : b.hard) (b.mesh.V(b.mesh.F(p.face, 0), 0) * p.bary(0) + b.mesh.V(b.mesh.F(p.face, 1), 0) * p.bary(1) +
                                    b.mesh.V(b.mesh.F(p.face, 2), 0) * p.bary(2) < 40 ? near : far).push_back(p);
  const Eigen::MatrixXd T = b.targets(0.8);
  Eigen::MatrixXd Tnear(near.size(), 3), Tfar(far.size(), 3);
  {
    int a = 0, c = 0;
    for (size_t i = 0; i < b.hard.size(); ++i) {
      const bool is_near = T(i, 0) < 40;
      (is_near ? Tnear.row(a++) : Tfar.row(c++)) = T.row(i);
    }
  }
  const int iters = 8;
  ArapConstraints only_near;
  only_near.hard = near;
  const Eigen::MatrixXd free_end = Arap(b.mesh, only_near).solve(ArapFrame{Tnear, {}}, iters);
  ArapConstraints zero = only_near;
  zero.soft = far;
  zero.soft_weights.assign(far.size(), 0.0);
  EXPECT_LT(max_row_distance(Arap(b.mesh, zero).solve(ArapFrame{Tnear, Tfar}, iters), free_end), 1e-9 * diag);

  ArapConstraints both = only_near;
  both.hard.insert(both.hard.end(), far.begin(), far.end());
  Eigen::MatrixXd Tboth(T.rows(), 3);
  Tboth << Tnear, Tfar;
  const Eigen::MatrixXd hard_result = Arap(b.mesh, both).solve(ArapFrame{Tboth, {}}, iters);
  double last = 1e300;
  for (double w : {1e0, 1e2, 1e4, 1e6}) {
    ArapConstraints soft = only_near;
    soft.soft = far;
    soft.soft_weights.assign(far.size(), w);
    const double d = max_row_distance(Arap(b.mesh, soft).solve(ArapFrame{Tnear, Tfar}, iters), hard_result);
    EXPECT_LT(d, last) << "weight " << w;
    last = d;
  }
  EXPECT_LT(last, 1e-4 * diag);
}

TEST(Arap, SoftConstraintsAloneFixTheMeshAndATranslationIsReached) {
  const Mesh m = icosphere(2, 10.0);
  const double diag = bounding_box_diagonal(m.V);
  ArapConstraints cons;
  cons.soft = random_surface_points(m, 4, 12);
  cons.soft_weights = {1, 0.5, 2, 1};
  const Arap arap(m, cons);
  const Eigen::RowVector3d t(-5, 2, 30);
  const Eigen::MatrixXd U = arap.solve(ArapFrame{{}, positions(m.V, m.F, cons.soft).rowwise() + t}, 3);
  EXPECT_LT(max_row_distance(U, m.V.rowwise() + t), 1e-10 * diag);
  // The exported system matrix is −L + DᵀWD (no hard rows here).
  const Eigen::SparseMatrix<double>& D = arap.soft_rows();
  const Eigen::VectorXd w = Eigen::Map<const Eigen::VectorXd>(cons.soft_weights.data(), 4);
  const Eigen::SparseMatrix<double> expect = -cotmatrix(m) + Eigen::SparseMatrix<double>(D.transpose() * w.asDiagonal() * D);
  EXPECT_LT((arap.system_matrix() - expect).norm(), 1e-12 * expect.norm());
  EXPECT_EQ(arap.hard_rows().rows(), 0);
}

TEST(Arap, GradientOfTheEnergyMatchesFiniteDifferences) {
  // By the envelope theorem ∇E(u) = 2 (K u − b(R*(u))) + 2 Dᵀ W (D u − t) with R* the local step's rotations:
  // this checks the right-hand side kernel (signs, weights, the sum of the face's three rotations).
  const Mesh m = icosphere(1, 5.0);
  ArapConstraints cons;
  cons.hard = random_surface_points(m, 1, 6);
  cons.soft = random_surface_points(m, 2, 7);
  cons.soft_weights = {0.7, 1.9};
  const Arap arap(m, cons);
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0, 0.3);
  Eigen::MatrixXd U = m.V;
  for (auto& x : U.reshaped()) x += g(rng);
  const ArapFrame frame{Eigen::MatrixXd::Zero(1, 3), positions(m.V, m.F, cons.soft) * 1.1};

  const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Vr = m.V, Ur = U;
  const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> Fr = m.F;
  const auto topo = ref::arap_topology<double>(m.num_vertices(), m.num_faces(), Vr.data(), Fr.data());
  std::vector<double> R(9 * m.num_vertices()), rhs(3 * m.num_vertices());
  ref::arap_local(topo.view(), 1, Ur.data(), R.data());
  ref::arap_rhs(topo.view(), 1, R.data(), rhs.data());
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> bmat(rhs.data(), m.num_vertices(), 3);
  Eigen::MatrixXd grad = 2 * (-cotmatrix(m) * U - bmat);
  for (size_t s = 0; s < cons.soft.size(); ++s) {
    const Eigen::Vector3d r = surface_point_position(U, m.F, cons.soft[s]) - frame.soft_targets.row(s).transpose();
    for (int a = 0; a < 3; ++a) grad.row(m.F(cons.soft[s].face, a)) += 2 * cons.soft_weights[s] * cons.soft[s].bary(a) * r.transpose();
  }
  const double h = 1e-6;
  for (int v = 0; v < m.num_vertices(); v += 5)
    for (int d = 0; d < 3; ++d) {
      Eigen::MatrixXd Up = U, Um = U;
      Up(v, d) += h;
      Um(v, d) -= h;
      const double fd = (arap.energy(Up, frame) - arap.energy(Um, frame)) / (2 * h);
      EXPECT_NEAR(fd, grad(v, d), 1e-5 * (1 + std::abs(grad(v, d)))) << v << "," << d;
    }
}

TEST(Arap, OneIterationEqualsTheReferenceKernelsLocalAndGlobalStep) {
  // geom's local step and right-hand side are its own (its own polar factor and weights); the shaders' references are
  // the oracle: one iteration from a random pose must equal u1 = A⁻¹ (b_ref(R_ref(u0)) + Dᵀ W t), A the system
  // matrix geom::Arap exposes (soft constraints only, so no Schur step enters). On a sphere (every ring curved) and
  // on a bar turned and scaled rigidly (rings on its flat sides stay flat: covariances of rank 2, the closed-form
  // polar factor's hard case).
  for (const bool flat : {false, true}) {
    const Mesh m = flat ? bar(8, 2, 2, Eigen::Vector3d(40, 10, 10)) : icosphere(2, 10.0);
    ArapConstraints cons;
    cons.soft = random_surface_points(m, 5, 21);
    cons.soft_weights = {0.5, 1.0, 2.0, 3.5, 0.25};
    const Arap arap(m, cons);
    std::mt19937 rng(22);
    std::normal_distribution<double> g(0, 1.5);
    Eigen::MatrixXd U0 = m.V * 1.1;
    if (flat)
      U0 = (m.V * Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix().transpose() * 1.1)
               .rowwise() + Eigen::RowVector3d(3, -2, 1);
    else
      for (auto& x : U0.reshaped()) x += g(rng);
    Eigen::MatrixXd T = positions(m.V, m.F, cons.soft);
    for (auto& x : T.reshaped()) x += g(rng);
    const ArapFrame frame{Eigen::MatrixXd::Zero(0, 3), T};

    const int n = m.num_vertices();
    const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Vr = m.V, Ur = U0;
    const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> Fr = m.F;
    const auto topo = ref::arap_topology<double>(n, m.num_faces(), Vr.data(), Fr.data());
    std::vector<double> R(9 * n, std::nan("")), rhs(3 * n, std::nan(""));
    ref::arap_local(topo.view(), 1, Ur.data(), R.data());
    ref::arap_rhs(topo.view(), 1, R.data(), rhs.data());
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> b(rhs.data(), n, 3);
    const Eigen::VectorXd w = Eigen::Map<const Eigen::VectorXd>(cons.soft_weights.data(), 5);
    const Eigen::MatrixXd full = b + arap.soft_rows().transpose() * w.asDiagonal() * T;
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(arap.system_matrix());
    const Eigen::MatrixXd expected = solver.solve(full);

    const Eigen::MatrixXd got = arap.solve(frame, 1, U0);
    EXPECT_LT(max_row_distance(got, expected), 1e-9 * bounding_box_diagonal(m.V));
    EXPECT_GT((got - U0).norm(), 1.0);  // the step moved the pose: the comparison is not of two copies of U0

    // And the energy at U0 from geom's own rotations equals the references' (same constraint term).
    double E_ref = 0.0;
    for (int f = 0; f < m.num_faces(); ++f)
      for (int c = 0; c < 3; ++c) {
        const int i = m.F(f, (c + 1) % 3), j = m.F(f, (c + 2) % 3);
        const Eigen::Vector3d e = Eigen::Map<const Eigen::Vector3d>(&topo.rest_edge[9 * f + 3 * c]);
        const Eigen::Vector3d d = (U0.row(i) - U0.row(j)).transpose();
        for (int a = 0; a < 3; ++a) {
          const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Rk(&R[9 * m.F(f, a)]);
          E_ref += topo.w[3 * f + c] * (d - Rk * e).squaredNorm();
        }
      }
    E_ref += w.dot((arap.soft_rows() * U0 - T).rowwise().squaredNorm());
    EXPECT_NEAR(arap.energy(U0, frame), E_ref, 1e-10 * E_ref);
  }
}

TEST(Arap, LocalStepFloatMatchesDouble) {
  const Mesh m = icosphere(2, 10.0);
  const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Vr = m.V;
  const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> Fr = m.F;
  const auto td = ref::arap_topology<double>(m.num_vertices(), m.num_faces(), Vr.data(), Fr.data());
  const auto tf = ref::arap_topology<float>(m.num_vertices(), m.num_faces(), Vr.data(), Fr.data());
  std::mt19937 rng(10);
  std::normal_distribution<double> g(0, 1.0);
  const int B = 3, n = m.num_vertices();
  std::vector<double> U(B * n * 3);
  for (int b = 0; b < B; ++b)
    for (int i = 0; i < n; ++i)
      for (int d = 0; d < 3; ++d) U[(b * n + i) * 3 + d] = Vr(i, d) * (1 + 0.2 * b) + g(rng);
  std::vector<float> Uf(U.begin(), U.end());
  std::vector<double> R(B * n * 9), rhs(B * n * 3);
  std::vector<float> Rf(B * n * 9, std::nanf("")), rhsf(B * n * 3, std::nanf(""));
  ref::arap_local(td.view(), B, U.data(), R.data());
  ref::arap_local(tf.view(), B, Uf.data(), Rf.data());
  ref::arap_rhs(td.view(), B, R.data(), rhs.data());
  ref::arap_rhs(tf.view(), B, Rf.data(), rhsf.data());
  double err_r = 0, err_b = 0, scale_b = 0;
  for (size_t k = 0; k < R.size(); ++k) err_r = std::max(err_r, std::abs(R[k] - Rf[k]));
  for (size_t k = 0; k < rhs.size(); ++k) err_b = std::max(err_b, std::abs(rhs[k] - rhsf[k])), scale_b = std::max(scale_b, std::abs(rhs[k]));
  EXPECT_LT(err_r, 1e-4);
  EXPECT_LT(err_b, 1e-4 * scale_b);
}

TEST(Arap, BadConstraintsAreInputErrors) {
  const Mesh m = icosphere(1);
  ArapConstraints none;
  EXPECT_THROW(Arap(m, none), InputError);  // nothing fixes the translation
  ArapConstraints zero_soft;
  zero_soft.soft = {{0, Eigen::Vector3d(1, 0, 0)}};
  zero_soft.soft_weights = {0.0};
  EXPECT_THROW(Arap(m, zero_soft), InputError);
  // Two spheres, a constraint on one only: the other floats.
  Mesh two = m;
  two.V.conservativeResize(2 * m.num_vertices(), 3);
  two.V.bottomRows(m.num_vertices()) = m.V.rowwise() + Eigen::RowVector3d(5, 0, 0);
  two.F.conservativeResize(2 * m.num_faces(), 3);
  two.F.bottomRows(m.num_faces()) = m.F.array() + m.num_vertices();
  ArapConstraints one;
  one.hard = {{0, Eigen::Vector3d(1, 0, 0)}};
  EXPECT_THROW(Arap(two, one), InputError);
  one.hard.push_back({m.num_faces() + 2, Eigen::Vector3d(0, 1, 0)});
  EXPECT_NO_THROW(Arap(two, one));
  ArapConstraints dup;
  dup.hard = {{3, Eigen::Vector3d(0.2, 0.3, 0.5)}, {3, Eigen::Vector3d(0.2, 0.3, 0.5)}};
  EXPECT_THROW(Arap(m, dup), InputError);
  ArapConstraints bad_face;
  bad_face.hard = {{m.num_faces(), Eigen::Vector3d(1, 0, 0)}};
  EXPECT_THROW(Arap(m, bad_face), InputError);
  ArapConstraints bad_bary;
  bad_bary.hard = {{0, Eigen::Vector3d(0.5, 0.6, 0)}};
  EXPECT_THROW(Arap(m, bad_bary), InputError);
  ArapConstraints weights;
  weights.soft = {{0, Eigen::Vector3d(1, 0, 0)}};
  EXPECT_THROW(Arap(m, weights), InputError);  // no weight given
  ArapConstraints ok;
  ok.hard = {{0, Eigen::Vector3d(1, 0, 0)}};
  Mesh stray = m;
  stray.V.conservativeResize(m.num_vertices() + 1, 3);
  stray.V.row(m.num_vertices()) << 9, 9, 9;
  EXPECT_THROW(Arap(stray, ok), InputError);  // a vertex in no face
  const Arap arap(m, ok);
  EXPECT_THROW(arap.solve(ArapFrame{Eigen::MatrixXd::Zero(2, 3), {}}, 1), InputError);  // wrong target count
}

TEST(Arap, TimingOnAMeshOfTenThousandVertices) {
  // Not a benchmark (bench/ is the place); prints the per-iteration cost of the reference for the report.
  const Mesh m = icosphere(5, 50.0);  // 10242 vertices
  ArapConstraints cons;
  cons.hard = random_surface_points(m, 10, 11);
  const auto t0 = std::chrono::steady_clock::now();
  const Arap arap(m, cons);
  const auto t1 = std::chrono::steady_clock::now();
  Eigen::MatrixXd T = positions(m.V, m.F, cons.hard);
  T.col(2).array() += 10;
  for (int B : {1, 16}) {
    std::vector<ArapFrame> frames(B, ArapFrame{T, {}});
    const auto a = std::chrono::steady_clock::now();
    const auto out = arap.solve(frames, 5);
    const auto c = std::chrono::steady_clock::now();
    std::printf("ARAP ref: n = %d, factor %.1f ms; B = %d: %.2f ms per iteration per frame\n", m.num_vertices(),
                std::chrono::duration<double, std::milli>(t1 - t0).count(), B,
                std::chrono::duration<double, std::milli>(c - a).count() / (5.0 * B));
    EXPECT_EQ(static_cast<int>(out.size()), B);
  }
}
