// Umeyama similarity and the alignment of a rat's reference frame onto the canonical surface.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>
#include <random>

#include "ratbody/error.hpp"
#include "ratbody/geom/align_to_canonical.hpp"
#include "ratbody/geom/primitives.hpp"
#include "ratbody/geom/umeyama.hpp"
#include "support/surface_points.hpp"

using namespace ratbody;
using namespace ratbody::geom;
using ratbody::test::positions;
using ratbody::test::random_surface_points;

TEST(GeomUmeyama, RecoversASimilarityExactlyAndRejectsDegenerateInput) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0, 10);
  Eigen::MatrixXd src(10, 3);
  for (auto& x : src.reshaped()) x = g(rng);
  Similarity truth;
  truth.scale = 1.7;
  truth.rotation = Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, -1, 0.2).normalized()).toRotationMatrix();
  truth.translation = Eigen::Vector3d(100, -20, 5);
  const Similarity s = umeyama_similarity(src, truth.apply(src));
  EXPECT_NEAR(s.scale, 1.7, 1e-12);
  EXPECT_LT((s.rotation - truth.rotation).norm(), 1e-12);
  EXPECT_LT((s.translation - truth.translation).norm(), 1e-10);
  EXPECT_NEAR(s.rotation.determinant(), 1.0, 1e-12);
  const Similarity rigid = umeyama_similarity(src, truth.apply(src), false);
  EXPECT_EQ(rigid.scale, 1.0);
  Eigen::MatrixXd line(4, 3);
  line << 0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3;
  EXPECT_THROW(umeyama_similarity(line, line), InputError);
  EXPECT_THROW(umeyama_similarity(src.topRows(2), src.topRows(2)), InputError);
}

TEST(GeomAlign, BringsADeformedScaledRatOntoTheCanonicalSurface) {
  // Canonical: an elongated body (a stretched icosphere). The "rat": the same body bent upwards (a non-rigid
  // change of pose), then moved by a similarity. Its markers are known points of the surface.
  Mesh canon = icosphere(3, 1.0);
  canon.V.col(0) *= 60;
  canon.V.col(1) *= 20;
  canon.V.col(2) *= 20;
  const double diag = bounding_box_diagonal(canon.V);
  CanonicalSurface cs{canon, random_surface_points(canon, 10, 2)};
  const std::vector<SurfacePoint> marker_truth = random_surface_points(canon, 40, 3);

  Eigen::MatrixXd bent = canon.V;
  for (Eigen::Index i = 0; i < bent.rows(); ++i) bent(i, 2) += 0.004 * bent(i, 0) * bent(i, 0);  // bend: up to 14 mm
  Similarity to_world;
  to_world.scale = 1.25;
  to_world.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  to_world.translation = Eigen::Vector3d(300, -150, 40);
  const Eigen::MatrixXd kp_world = to_world.apply(positions(bent, canon.F, cs.keypoints));
  const Eigen::MatrixXd markers_world = to_world.apply(positions(bent, canon.F, marker_truth));

  const Alignment a = align_to_canonical(cs, kp_world, markers_world);
  EXPECT_NEAR(a.similarity.scale, 1 / 1.25, 0.05);
  EXPECT_LT(a.keypoint_error.maxCoeff(), 1e-6 * diag);
  EXPECT_LT(a.marker_distance.maxCoeff(), 0.02 * diag);
  // Each marker's place on S̃ is near where it truly is on S̃.
  const Eigen::MatrixXd got = positions(canon.V, canon.F, a.markers), want = positions(canon.V, canon.F, marker_truth);
  const Eigen::VectorXd err = (got - want).rowwise().norm();
  std::printf("align: scale %.4f (truth %.4f), marker distance max %.3f mm, place on S~ error mean %.3f max %.3f mm "
              "(diag %.1f mm)\n", a.similarity.scale, 1 / 1.25, a.marker_distance.maxCoeff(), err.mean(), err.maxCoeff(), diag);
  EXPECT_LT(err.mean(), 0.02 * diag) << "max " << err.maxCoeff();
  EXPECT_LT(err.maxCoeff(), 0.06 * diag);
  for (const auto& p : a.markers) EXPECT_NEAR(p.bary.sum(), 1.0, 1e-12);
}

TEST(GeomAlign, BadInputIsAnInputError) {
  const Mesh canon = icosphere(2, 10.0);
  CanonicalSurface cs{canon, random_surface_points(canon, 4, 5)};
  EXPECT_THROW(align_to_canonical(cs, Eigen::MatrixXd::Zero(3, 3), Eigen::MatrixXd::Zero(0, 3)), InputError);
  AlignmentOptions bad;
  bad.outer_iterations = 0;
  EXPECT_THROW(align_to_canonical(cs, positions(canon.V, canon.F, cs.keypoints), Eigen::MatrixXd::Zero(0, 3), bad), InputError);
}
