// The model's host-side pieces: L_p and L_s against central differences in double, the frame normalisation,
// the positional features.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "ratbody/geom/laplace_beltrami.hpp"
#include "ratbody/geom/primitives.hpp"
#include "ratbody/model/batch_losses.hpp"
#include "ratbody/model/losses.hpp"
#include "ratbody/model/normalisation.hpp"
#include "ratbody/model/position_consistency.hpp"
#include "ratbody/model/positional_encoding.hpp"
#include "ratbody/model/silhouette_loss.hpp"
#include "support/files.hpp"
#include "support/surface_points.hpp"
#include "support/vk_fixture.hpp"

namespace ratbody {
namespace {

Eigen::MatrixXd random_points(int n, unsigned seed, double scale = 1.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, scale);
  Eigen::MatrixXd X(n, 3);
  for (int i = 0; i < n; ++i) X.row(i) << g(rng), g(rng), g(rng);
  return X;
}

// Central differences of f along every coordinate of X (double), against the analytic gradient.
template <class F>
void expect_gradient_matches(const F& f, const Eigen::MatrixXd& X, double h, double tol) {
  Eigen::MatrixXd g;
  f(X, &g);
  double worst = 0, scale = g.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 0) << "gradient is zero: the test would prove nothing";
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    for (int a = 0; a < 3; ++a) {
      Eigen::MatrixXd p = X, m = X;
      p(i, a) += h, m(i, a) -= h;
      const double fd = (f(p, nullptr) - f(m, nullptr)) / (2 * h);
      worst = std::max(worst, std::abs(fd - g(i, a)));
    }
  EXPECT_LT(worst / scale, tol);
}

TEST(ModelLosses, position_consistency_is_zero_on_the_reference_and_any_similarity_of_it) {
  const Eigen::MatrixXd ref = random_points(40, 1);
  const auto pc = model::PositionConsistency::build(ref);
  EXPECT_LT(pc.loss(ref), 1e-12);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::MatrixXd moved = ((ref * R.transpose()) * 1.7).rowwise() + Eigen::RowVector3d(3, -2, 5);
  EXPECT_LT(pc.loss(moved), 1e-10) << "L_p must not penalise rotation, scale or translation";
  EXPECT_GT(pc.loss(random_points(40, 2)), 0.1);
}

TEST(ModelLosses, position_consistency_handles_points_that_share_a_place) {
  // Two rats' markers can land on the same place of S̃: every point still gets a proper triangle.
  Eigen::MatrixXd ref(40, 3);
  ref << random_points(20, 8), random_points(20, 8);
  const auto pc = model::PositionConsistency::build(ref);
  EXPECT_LT(pc.loss(ref), 1e-12);
  EXPECT_TRUE(pc.eta.allFinite() && pc.weights.allFinite());
}

TEST(ModelLosses, position_consistency_gradient_matches_central_differences) {
  const auto pc = model::PositionConsistency::build(random_points(30, 3));
  const Eigen::MatrixXd x = random_points(30, 4);  // far from the reference: every term has a gradient
  expect_gradient_matches([&](const Eigen::MatrixXd& X, Eigen::MatrixXd* g) { return pc.loss(X, g); }, x, 1e-6, 1e-6);
}

TEST(ModelLosses, position_consistency_rejects_bad_input) {
  EXPECT_NE(test::error_of([] { model::PositionConsistency::build(random_points(3, 1)); }).find("at least 4"), std::string::npos);
  const auto pc = model::PositionConsistency::build(random_points(10, 1));
  EXPECT_NE(test::error_of([&] { pc.loss(random_points(9, 1)); }).find("10x3"), std::string::npos);
}

model::PinholeCamera test_camera() {
  model::PinholeCamera c;
  c.width = 64, c.height = 48;
  c.K << 40, 0.5, 31.5, 0, 42, 23.5, 0, 0, 1;
  c.k1 = -0.12, c.k2 = 0.02, c.p1 = 0.001, c.p2 = -0.002, c.k3 = 0.003;
  c.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  c.t = Eigen::Vector3d(5, -3, 400);
  return c;
}

// The batch losses on each backend are the per-frame host losses (marker_loss, PositionConsistency::loss)
// summed over the frames, and their gradients the weighted per-frame gradients.
TEST(ModelLosses, batch_losses_on_the_backends_equal_the_per_frame_losses) {
  const int N = 30, B = 5;
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd reference(N, 3);
  for (int j = 0; j < N; ++j) reference.row(j) << 3 * g(rng), g(rng), g(rng);
  const auto pc = model::PositionConsistency::build(reference);
  std::vector<model::PreparedFrame> frames(B);
  std::vector<Eigen::MatrixXd> x(B);
  for (int f = 0; f < B; ++f) {
    x[f] = 1.1 * reference + 0.2 * Eigen::MatrixXd::NullaryExpr(N, 3, [&] { return g(rng); });
    frames[f].target = Eigen::MatrixXd::Zero(N, 3);
    frames[f].target_mask.assign(N, false);
    for (int j = 0; j < N; ++j)
      if (f != 3 && (j + f) % 3 != 0) {  // frame 3 has no targets
        frames[f].target_mask[j] = true;
        frames[f].target.row(j) = reference.row(j) + 0.3 * Eigen::RowVector3d(g(rng), g(rng), g(rng));
      }
  }
  const double w3 = 0.7, wp = 0.4;
  double want3 = 0, wantp = 0;
  std::vector<Eigen::MatrixXd> want(B);
  for (int f = 0; f < B; ++f) {
    Eigen::MatrixXd g3, gp;
    want3 += model::marker_loss(frames[f], x[f], &g3);
    wantp += pc.loss(x[f], &gp);
    want[f] = w3 * g3 + wp * gp;
  }
  std::vector<const model::PreparedFrame*> ptrs;
  for (const auto& f : frames) ptrs.push_back(&f);
  for (auto& be : test::both_backends()) {
    model::BatchLosses losses(*be, pc);
    std::vector<Eigen::MatrixXd> grads;
    const model::BatchLossValues v = losses.evaluate(ptrs, x, w3, wp, grads);
    EXPECT_NEAR(v.l3d, want3, 1e-5 * want3) << be->name();
    EXPECT_NEAR(v.lp, wantp, 1e-5 * wantp) << be->name();
    EXPECT_GT(wantp, 1e-3);
    ASSERT_EQ(grads.size(), size_t(B));
    for (int f = 0; f < B; ++f) EXPECT_LT((grads[f] - want[f]).cwiseAbs().maxCoeff(), 1e-5) << be->name() << " frame " << f;
    EXPECT_THROW(losses.evaluate(ptrs, std::vector<Eigen::MatrixXd>(B - 1, x[0]), w3, wp, grads), InputError);
  }
}

TEST(ModelLosses, projection_jacobian_matches_central_differences) {
  const auto cam = test_camera();
  const Eigen::MatrixXd X = random_points(20, 5, 60);
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    Eigen::Vector2d uv, up, um;
    Eigen::Matrix<double, 2, 3> J;
    ASSERT_TRUE(cam.project(X.row(i).transpose(), uv, &J));
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3d p = X.row(i).transpose(), m = p;
      p(a) += 1e-5, m(a) -= 1e-5;
      cam.project(p, up), cam.project(m, um);
      EXPECT_NEAR(((up - um) / 2e-5 - J.col(a)).norm(), 0, 1e-6 * J.norm());
    }
  }
  Eigen::Vector2d uv(-7, -7);
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0, 0, -1000) - cam.R.transpose() * cam.t, uv));
  EXPECT_EQ(uv, Eigen::Vector2d(-7, -7)) << "a point behind the camera writes nothing";
}

TEST(ModelLosses, silhouette_distance_is_zero_on_the_mask_and_grows_outside) {
  const auto cam = test_camera();
  std::vector<unsigned char> mask(64 * 48, 0);
  for (int y = 10; y < 30; ++y)
    for (int x = 20; x < 40; ++x) mask[y * 64 + x] = 255;
  const auto v = model::SilhouetteView::from_mask(cam, mask);
  EXPECT_EQ(v.sample({25, 15}), 0.0);
  EXPECT_NEAR(v.sample({45, 20}), 6.0, 0.05);   // 6 px right of the last mask column (39)
  EXPECT_NEAR(v.sample({80, 20}), 24.0 + 17.0, 0.05) << "beyond the border: border distance plus the overshoot";
  EXPECT_NE(test::error_of([&] { model::SilhouetteView::from_mask(cam, std::vector<unsigned char>(10)); }).find("pixels"),
            std::string::npos);
}

TEST(ModelLosses, silhouette_loss_gradient_matches_central_differences) {
  const auto cam = test_camera();
  std::vector<unsigned char> mask(64 * 48, 0);
  for (int y = 20; y < 26; ++y)
    for (int x = 28; x < 34; ++x) mask[y * 64 + x] = 255;
  const std::vector<model::SilhouetteView> views{model::SilhouetteView::from_mask(cam, mask)};
  // Points well outside the small mask and inside the image: the distance field is smooth there except on its
  // ridges; random points avoid them with probability one, and the step is small against a pixel.
  const Eigen::MatrixXd X = random_points(12, 7, 40);
  expect_gradient_matches([&](const Eigen::MatrixXd& P, Eigen::MatrixXd* g) { return model::silhouette_loss(views, P, g); },
                          X, 1e-4, 2e-3);
}

TEST(ModelNormalisation, a_rat_facing_any_way_is_turned_to_face_plus_x_and_back) {
  const std::vector<std::string> names = {"nose", "eye_left", "eye_right", "ear_left", "ear_right", "paw_front_left",
                                          "paw_front_right", "paw_back_left", "paw_back_right", "tail_base"};
  const auto roles = model::heading_roles(names);
  // A schematic rat facing +x (left is +y), mm.
  Eigen::MatrixXd P(10, 3);
  P << 100, 0, 30, 85, 10, 35, 85, -10, 35, 70, 14, 40, 70, -14, 40, 60, 15, 0, 60, -15, 0, -20, 20, 0, -20, -20, 0,
      -50, 0, 20;
  const std::vector<bool> all(10, true);
  for (double angle : {0.0, 1.0, -2.5, 3.0}) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::MatrixXd W = (P * R.transpose()).rowwise() + Eigen::RowVector3d(40, -70, 0);
    const auto h = model::heading(W, all, roles);
    ASSERT_TRUE(h);
    EXPECT_NEAR(std::remainder(*h - angle, 2 * M_PI), 0, 1e-9);
    const auto t = model::frame_transform(W, all, roles, P / 150.0, 150.0);
    ASSERT_TRUE(t);
    const Eigen::MatrixXd m = t->to_model(W);
    EXPECT_LT((m - (P.rowwise() - P.colwise().mean()) / 150.0 - Eigen::MatrixXd::Ones(10, 1) * (P.colwise().mean() / 150.0)).norm(), 1e-9);
    EXPECT_LT((t->to_world(m) - W).norm(), 1e-9);
  }
  // Only the tail base and one paw: no heading.
  std::vector<bool> few(10, false);
  few[9] = few[5] = true;
  EXPECT_FALSE(model::heading(P, few, roles));
  EXPECT_NE(test::error_of([] { model::heading_roles({"a", "b", "c"}); }).find("heading"), std::string::npos);
}

TEST(ModelPositionalEncoding, features_are_sinusoids_of_normalised_eigenfunctions) {
  const geom::Mesh sphere = geom::icosphere(2, 10.0);
  const auto lb = geom::laplace_beltrami_basis(sphere, 9);
  model::PositionalEncodingConfig c{8, 2};
  const auto pts = test::random_surface_points(sphere, 25, 3);
  const Eigen::MatrixXd f = model::positional_features(lb.eigenvectors, sphere.F, pts, c);
  ASSERT_EQ(f.rows(), 25);
  ASSERT_EQ(f.cols(), 32);
  const Eigen::MatrixXd coords = geom::interpolate_on_surface(lb.eigenvectors, sphere.F, pts);
  for (int p = 0; p < 25; ++p)
    for (int i = 0; i < 8; ++i) {
      const double u = coords(p, i + 1) / lb.eigenvectors.col(i + 1).cwiseAbs().maxCoeff();
      EXPECT_NEAR(f(p, 2 * i), std::sin(M_PI * u), 1e-12);
      EXPECT_NEAR(f(p, 2 * (8 + i) + 1), std::cos(2 * M_PI * u), 1e-12);
    }
  EXPECT_NE(test::error_of([&] { model::positional_features(lb.eigenvectors, sphere.F, pts, {9, 2}); }).find("needs 10"),
            std::string::npos);
}

}  // namespace
}  // namespace ratbody
