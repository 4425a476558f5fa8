// The model's host-side pieces: L_p, L_s and L_c against central differences in double, the frame normalisation,
// the positional features.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "ratbody/geom/laplace_beltrami.hpp"
#include "ratbody/geom/primitives.hpp"
#include "ratbody/model/batch_losses.hpp"
#include "ratbody/model/contour_loss.hpp"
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

// A mask of test_camera()'s size, on over the pixels [x0, x1) × [y0, y1).
std::vector<unsigned char> rectangle_mask(int x0, int x1, int y0, int y1) {
  std::vector<unsigned char> mask(64 * 48, 0);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) mask[y * 64 + x] = 255;
  return mask;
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
  const auto mask = rectangle_mask(20, 40, 10, 30);
  const auto v = model::SilhouetteView::from_mask(cam, mask);
  EXPECT_EQ(v.sample({25, 15}), 0.0);
  EXPECT_NEAR(v.sample({45, 20}), 6.0, 0.05);   // 6 px right of the last mask column (39)
  EXPECT_NEAR(v.sample({80, 20}), 24.0 + 17.0, 0.05) << "beyond the border: border distance plus the overshoot";
  EXPECT_NE(test::error_of([&] { model::SilhouetteView::from_mask(cam, std::vector<unsigned char>(10)); }).find("pixels"),
            std::string::npos);
}

TEST(ModelLosses, silhouette_loss_gradient_matches_central_differences) {
  const auto cam = test_camera();
  const auto mask = rectangle_mask(28, 34, 20, 26);
  const std::vector<model::SilhouetteView> views{model::SilhouetteView::from_mask(cam, mask)};
  // Points well outside the small mask and inside the image: the distance field is smooth there except on its
  // ridges; random points avoid them with probability one, and the step is small against a pixel.
  const Eigen::MatrixXd X = random_points(12, 7, 40);
  expect_gradient_matches([&](const Eigen::MatrixXd& P, Eigen::MatrixXd* g) { return model::silhouette_loss(views, P, g); },
                          X, 1e-4, 2e-3);
}

TEST(ModelLosses, contour_distance_is_zero_at_the_mask_boundary_and_grows_inside_and_out) {
  const auto cam = test_camera();
  const auto mask = rectangle_mask(20, 40, 10, 30);
  const auto v = model::SilhouetteView::from_mask(cam, mask);
  const auto in = model::InsideDistance::from_view(v);
  EXPECT_EQ(in.x0, 19);
  EXPECT_EQ(in.y0, 9);
  EXPECT_EQ(in.width, 22) << "the mask's box grown by a pixel";
  EXPECT_EQ(in.height, 22);
  auto d = [&](double x, double y) { return v.sample({x, y}) + in.sample({x, y}) - 1; };
  EXPECT_NEAR(d(20, 20), 0.0, 1e-6) << "the mask's first column";
  EXPECT_NEAR(d(19, 20), 0.0, 1e-6) << "the column before it";
  EXPECT_NEAR(d(30, 20), 9.0, 0.05) << "10 px from the nearest pixel off the mask";
  EXPECT_NEAR(d(45, 20), 5.0, 0.05);
  EXPECT_EQ(in.sample({5, 5}), 0.0) << "off the box";
  const auto empty = model::InsideDistance::from_view(model::SilhouetteView::from_mask(cam, std::vector<unsigned char>(64 * 48, 0)));
  EXPECT_EQ(empty.width, 0);
  EXPECT_EQ(empty.sample({30, 20}), 0.0);
}

TEST(ModelLosses, contour_loss_gradient_matches_central_differences) {
  const auto cam = test_camera();
  const auto mask = rectangle_mask(22, 42, 12, 34);
  const std::vector<model::SilhouetteView> views{model::SilhouetteView::from_mask(cam, mask)};
  const std::vector<model::InsideDistance> inside{model::InsideDistance::from_view(views[0])};
  // Points inside and outside the mask; every pair counts (max_cos above 1) and τ is out of reach, so the loss is
  // smooth except on the fields' ridges and the boundary's zero band, which random points avoid.
  const Eigen::MatrixXd X = random_points(16, 11, 60);
  const Eigen::MatrixXd normals = random_points(16, 12).rowwise().normalized();
  const auto pairs = model::contour_pairs(views, X, normals, 2.0);
  ASSERT_EQ(pairs.size(), 16u);
  expect_gradient_matches(
      [&](const Eigen::MatrixXd& P, Eigen::MatrixXd* g) { return model::contour_loss(views, inside, pairs, P, 100.0, g); }, X,
      1e-4, 2e-3);
  // Beyond τ a pair costs τ² and pulls no more; on the boundary's pixels (d ≤ 0) it costs nothing.
  const double tau = 0.5;
  Eigen::MatrixXd g;
  const double small = model::contour_loss(views, inside, pairs, X, tau, &g);
  double expected = 0;
  int pulled = 0;
  for (Eigen::Index j = 0; j < X.rows(); ++j) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(cam.project(X.row(j).transpose(), uv));
    const double d = std::max(0.0, views[0].sample(uv) + inside[0].sample(uv) - 1);
    expected += std::min(d, tau) * std::min(d, tau) / X.rows();
    if (d > 0 && d < tau) ++pulled;
    else EXPECT_EQ(g.row(j).norm(), 0.0) << j;
  }
  EXPECT_NEAR(small, expected, 1e-12);
  EXPECT_LT(pulled, X.rows()) << "some pairs beyond τ";
}

// A sphere seen by a pinhole camera: the points seen edge-on are on its outline, and those of a sphere 10 % too
// small, all inside the mask (L_s = 0), are pulled outwards by L_c.
TEST(ModelLosses, contour_loss_pulls_a_shrunk_sphere_out_to_its_silhouette) {
  model::PinholeCamera cam;
  cam.width = 160, cam.height = 120;
  cam.K << 300, 0, 79.5, 0, 300, 59.5, 0, 0, 1;
  cam.R = Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 0.3, 0).normalized()).toRotationMatrix();
  cam.t = Eigen::Vector3d(4, -2, 600);
  const double radius = 50;
  const Eigen::Vector3d centre = Eigen::Vector3d::Zero(), eye = -cam.R.transpose() * cam.t;
  std::vector<unsigned char> mask(160 * 120, 0);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {  // the pixel's ray meets the sphere
      const Eigen::Vector3d ray = (cam.R.transpose() * cam.K.inverse() * Eigen::Vector3d(x, y, 1)).normalized();
      const Eigen::Vector3d to = centre - eye;
      mask[y * 160 + x] = (to - to.dot(ray) * ray).norm() < radius ? 255 : 0;
    }
  const std::vector<model::SilhouetteView> views{model::SilhouetteView::from_mask(cam, mask)};
  const std::vector<model::InsideDistance> inside{model::InsideDistance::from_view(views[0])};
  // Points spread over the sphere (a Fibonacci lattice), normals radial.
  const int n = 2000;
  Eigen::MatrixXd normals(n, 3);
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z), phi = i * 2.399963229728653;
    normals.row(i) << r * std::cos(phi), r * std::sin(phi), z;
  }
  const Eigen::MatrixXd on = radius * normals, shrunk = 0.9 * radius * normals;
  const auto pairs_on = model::contour_pairs(views, on, normals, 0.1);
  const auto pairs_shrunk = model::contour_pairs(views, shrunk, normals, 0.1);
  ASSERT_GT(pairs_on.size(), 50u);
  ASSERT_GT(pairs_shrunk.size(), 50u);
  EXPECT_LT(pairs_on.size(), size_t(0.2 * n)) << "only the points seen edge-on";
  EXPECT_EQ(model::silhouette_loss(views, shrunk), 0.0) << "all inside: L_s says nothing";
  Eigen::MatrixXd g;
  const double l_on = model::contour_loss(views, inside, pairs_on, on, 8.0);
  const double l_shrunk = model::contour_loss(views, inside, pairs_shrunk, shrunk, 8.0, &g);
  EXPECT_LT(l_on, 0.5) << "the outline projects onto the boundary";
  EXPECT_GT(l_shrunk, 2.0) << "5 mm at 600 mm: 2.5 px inside";
  EXPECT_GT(l_shrunk, 8 * l_on);
  for (const auto& p : pairs_shrunk)  // a descent step moves every edge-on point outwards
    EXPECT_LT(g.row(p.point).dot(normals.row(p.point)), 0.0) << p.point;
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
