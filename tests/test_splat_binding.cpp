// GaussianRat's binding (splat/binding.hpp): the backward pass against central differences in double, rigid
// motions, scale following the face size, bad input, the initialisation.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include "ratbody/error.hpp"
#include "ratbody/splat/binding.hpp"
#include "ratbody/splat/free_gaussians.hpp"

namespace ratbody::splat {
namespace {

struct Scene {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  BoundGaussians g;
  Eigen::VectorXd pose;
};

// A random bumpy grid mesh (well-shaped faces) with random parameters.
Scene random_scene(std::uint64_t seed, int per_face = 2, int D = 4) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Scene s;
  const int nx = 4, ny = 3;
  s.V.resize(nx * ny, 3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) s.V.row(j * nx + i) << 10.0 * i + 2 * u(rng), 10.0 * j + 2 * u(rng), 3 * u(rng);
  std::vector<Eigen::Vector3i> faces;
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      faces.emplace_back(a, b, d);
      faces.emplace_back(a, d, c);
    }
  s.F.resize(static_cast<int>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) s.F.row(static_cast<int>(f)) = faces[f].transpose();
  BindingInit init;
  init.per_face = per_face;
  init.seed = seed;
  s.g = init_binding(s.F.rows(), D, init);
  const int n = s.g.size();
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) s.g.bary(i, c) = u(rng), s.g.log_scale(i, c) = 0.5 * u(rng) - 1, s.g.colour(i, c) = u(rng);
    s.g.offset[i] = u(rng);
    for (int d = 0; d < D; ++d) s.g.pose_weights(i, d) = u(rng);
    for (int c = 0; c < 4; ++c) s.g.rotation(i, c) = u(rng);
    s.g.opacity[i] = 2 * u(rng);
  }
  s.pose = Eigen::VectorXd::NullaryExpr(D, [&] { return u(rng); });
  return s;
}

// A fixed random linear functional of the world Gaussians: loss = Σ W ⊙ world.
struct Probe {
  WorldGradients W;
  double operator()(const WorldGaussians& w) const {
    return (W.means.cwiseProduct(w.means)).sum() + (W.covs.cwiseProduct(w.covs)).sum() +
           W.opacity.dot(w.opacity) + (W.colour.cwiseProduct(w.colour)).sum();
  }
};

Probe random_probe(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  auto r = [&](int rows, int cols) { return Eigen::MatrixXd(Eigen::MatrixXd::NullaryExpr(rows, cols, [&] { return u(rng); })); };
  Probe p;
  p.W.means = r(n, 3);
  p.W.covs = r(n, 6);
  p.W.opacity = r(n, 1);
  p.W.colour = r(n, 3);
  return p;
}

// Central difference of loss(x) for every entry of the matrix x (perturbed in place), against `analytic`.
template <class M>
void check_entries(const std::string& what, M& x, const M& analytic, const std::function<double()>& loss) {
  ASSERT_EQ(x.rows(), analytic.rows()) << what;
  ASSERT_EQ(x.cols(), analytic.cols()) << what;
  const double h = 1e-6;
  double worst = 0;
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      const double keep = x(i, j);
      x(i, j) = keep + h;
      const double lp = loss();
      x(i, j) = keep - h;
      const double lm = loss();
      x(i, j) = keep;
      const double num = (lp - lm) / (2 * h);
      const double err = std::abs(num - analytic(i, j)) / std::max(1.0, std::abs(num));
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-6) << what << "(" << i << "," << j << "): numeric " << num << " analytic " << analytic(i, j);
    }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2e", worst);
  ::testing::Test::RecordProperty(what, buf);
}

TEST(SplatBinding, BackwardMatchesCentralDifferences) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Scene s = random_scene(seed);
    const Probe probe = random_probe(s.g.size(), seed + 100);
    const BindingGradients g = bind_backward(s.V, s.F, s.g, s.pose, probe.W);
    auto loss = [&] { return probe(bind(s.V, s.F, s.g, s.pose)); };
    check_entries("bary", s.g.bary, g.params.bary, loss);
    check_entries("offset", s.g.offset, g.params.offset, loss);
    check_entries("pose_weights", s.g.pose_weights, g.params.pose_weights, loss);
    check_entries("log_scale", s.g.log_scale, g.params.log_scale, loss);
    check_entries("rotation", s.g.rotation, g.params.rotation, loss);
    check_entries("opacity", s.g.opacity, g.params.opacity, loss);
    check_entries("colour", s.g.colour, g.params.colour, loss);
    check_entries("vertices", s.V, g.vertices, loss);
  }
}

TEST(SplatBinding, MovesRigidlyWithTheMesh) {
  Scene s = random_scene(7);
  const WorldGaussians a = bind(s.V, s.F, s.g, s.pose);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  const Eigen::RowVector3d t(30, -12, 140);
  const Eigen::MatrixXd V2 = (s.V * R.transpose()).rowwise() + t;
  const WorldGaussians b = bind(V2, s.F, s.g, s.pose);
  for (int i = 0; i < a.size(); ++i) {
    const Eigen::Vector3d mu = R * a.means.row(i).transpose() + t.transpose();
    EXPECT_LT((mu - b.means.row(i).transpose()).norm(), 1e-9) << i;
    auto full = [](const Eigen::MatrixXd& c, int i) {
      Eigen::Matrix3d S;
      S << c(i, 0), c(i, 1), c(i, 2), c(i, 1), c(i, 3), c(i, 4), c(i, 2), c(i, 4), c(i, 5);
      return S;
    };
    const Eigen::Matrix3d Sa = R * full(a.covs, i) * R.transpose(), Sb = full(b.covs, i);
    EXPECT_LT((Sa - Sb).norm(), 1e-9 * std::max(1.0, Sb.norm())) << i;
    EXPECT_EQ(a.opacity[i], b.opacity[i]);
  }
}

TEST(SplatBinding, ScaleFollowsFaceSizeAndPlaceStaysOnTheFace) {
  Scene s = random_scene(11, 1, 0);
  s.g.offset.setZero();
  const WorldGaussians a = bind(s.V, s.F, s.g, s.pose);
  const WorldGaussians b = bind(2.5 * s.V, s.F, s.g, s.pose);
  const FaceFrames fa = face_frames(s.V, s.F), fb = face_frames(2.5 * s.V, s.F);
  for (int f = 0; f < s.F.rows(); ++f) EXPECT_NEAR(fb.size[f], 2.5 * fa.size[f], 1e-9);
  for (int i = 0; i < a.size(); ++i) {
    // Scaling the mesh by 2.5 scales every standard deviation by 2.5: the covariance by 6.25.
    EXPECT_LT((b.covs.row(i) - 6.25 * a.covs.row(i)).norm(), 1e-9 * b.covs.row(i).norm()) << i;
    EXPECT_LT((b.means.row(i) - 2.5 * a.means.row(i)).norm(), 1e-9 * b.means.row(i).norm()) << i;
    // With l = 0 the mean lies in its face's plane, inside the triangle.
    const int f = s.g.face[i];
    const Eigen::Vector3d v0 = s.V.row(s.F(f, 0)), v1 = s.V.row(s.F(f, 1)), v2 = s.V.row(s.F(f, 2));
    const Eigen::Vector3d n = (v1 - v0).cross(v2 - v0).normalized();
    const Eigen::Vector3d mu = a.means.row(i).transpose();
    EXPECT_NEAR((mu - v0).dot(n), 0, 1e-9);
    for (auto [p, q] : {std::pair{v0, v1}, std::pair{v1, v2}, std::pair{v2, v0}}) EXPECT_GT((q - p).cross(mu - p).dot(n), 0);
  }
  // A unit right triangle with legs 2 and 3 along x and y: size (2 + 3)/2, frame [x y z], σ = 0 gives
  // standard deviations size along every axis.
  Eigen::MatrixXd V(3, 3);
  V << 0, 0, 0, 2, 0, 0, 0, 3, 0;
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, 2;
  BoundGaussians g = init_binding(1, 0, {});
  g.log_scale.row(0) << 0, std::log(2.0), std::log(0.5);
  const WorldGaussians w = bind(V, F, g, Eigen::VectorXd());
  EXPECT_NEAR(face_frames(V, F).size[0], 2.5, 1e-12);
  EXPECT_NEAR(w.covs(0, 0), 2.5 * 2.5, 1e-9);
  EXPECT_NEAR(w.covs(0, 3), 5.0 * 5.0, 1e-9);
  EXPECT_NEAR(w.covs(0, 5), 1.25 * 1.25, 1e-9);
  EXPECT_NEAR(w.covs(0, 1), 0, 1e-9);
}

TEST(SplatBinding, NormalDistanceFollowsThePose) {
  Scene s = random_scene(5, 1, 3);
  s.g.pose_weights.setZero();
  s.g.pose_weights.col(1).setConstant(2.0);  // l = l' + 2 P̂_1
  Eigen::VectorXd p0 = Eigen::VectorXd::Zero(3), p1 = p0;
  p1[1] = 1.5;
  const WorldGaussians a = bind(s.V, s.F, s.g, p0), b = bind(s.V, s.F, s.g, p1);
  for (int i = 0; i < a.size(); ++i) {
    const int f = s.g.face[i];
    const Eigen::Vector3d v0 = s.V.row(s.F(f, 0)), v1 = s.V.row(s.F(f, 1)), v2 = s.V.row(s.F(f, 2));
    const Eigen::Vector3d n = (v1 - v0).cross(v2 - v0).normalized();
    EXPECT_LT(((b.means.row(i) - a.means.row(i)).transpose() - 3.0 * n).norm(), 1e-9);
    EXPECT_EQ(a.covs.row(i), b.covs.row(i));
  }
}

TEST(SplatBinding, BadInputNamesTheField) {
  auto expect_error = [](const std::function<void()>& f, const std::string& needle) {
    try {
      f();
      ADD_FAILURE() << "no error; expected one naming " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  const Scene s = random_scene(3);
  {
    Scene t = s;
    t.g.face[4] = static_cast<int>(s.F.rows());
    expect_error([&] { bind(t.V, t.F, t.g, t.pose); }, "face id");
  }
  {
    Scene t = s;
    t.g.colour = Eigen::MatrixXd::Zero(s.g.size() - 1, 3);
    expect_error([&] { bind(t.V, t.F, t.g, t.pose); }, "colour");
  }
  {
    Scene t = s;
    t.pose = Eigen::VectorXd::Zero(s.pose.size() + 1);
    expect_error([&] { bind(t.V, t.F, t.g, t.pose); }, "pose_weights");
  }
  {
    Scene t = s;
    t.g.log_scale(0, 0) = std::nan("");
    expect_error([&] { bind(t.V, t.F, t.g, t.pose); }, "log_scale");
  }
  {
    WorldGradients w = random_probe(s.g.size() + 1, 1).W;
    expect_error([&] { bind_backward(s.V, s.F, s.g, s.pose, w); }, "grad.means");
  }
  {
    Scene t = s;
    t.V.row(t.F(0, 1)) = t.V.row(t.F(0, 0));
    expect_error([&] { bind(t.V, t.F, t.g, t.pose); }, "face 0");
  }
  expect_error([] { init_binding(10, 0, {.per_face = 0}); }, "per_face");
}

TEST(SplatBinding, InitialisationIsSeededAndCoversEveryFace) {
  BindingInit init;
  init.per_face = 3;
  init.seed = 9;
  const BoundGaussians a = init_binding(50, 30, init), b = init_binding(50, 30, init);
  init.seed = 10;
  const BoundGaussians c = init_binding(50, 30, init);
  ASSERT_EQ(a.size(), 150);
  EXPECT_EQ(a.bary, b.bary);
  EXPECT_EQ(a.colour, b.colour);
  EXPECT_NE(a.bary, c.bary);
  std::vector<int> per_face(50, 0);
  for (int i = 0; i < a.size(); ++i) ++per_face[a.face[i]];
  for (int k : per_face) EXPECT_EQ(k, 3);
  EXPECT_TRUE(a.pose_weights.isZero());
  EXPECT_TRUE(a.offset.isZero());
  for (int i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(1 / (1 + std::exp(-a.opacity[i])), 0.1, 1e-12);
    EXPECT_LT(a.log_scale(i, 2), a.log_scale(i, 0));  // flat along the normal
  }
  const BoundGaussians s = select(a, {5, 0});
  EXPECT_EQ(s.size(), 2);
  EXPECT_EQ(s.bary.row(0), a.bary.row(5));
  const BoundGaussians cat = concatenate(a, s);
  EXPECT_EQ(cat.size(), 152);
  EXPECT_EQ(cat.face[151], a.face[0]);
}

TEST(SplatFreeGaussians, BackwardMatchesCentralDifferencesAndStartsOnTheBinding) {
  Scene s = random_scene(21);
  FreeGaussians f = free_from_binding(s.V, s.F, s.g, s.pose);
  // The free Gaussians made from the binding are the bound ones in world space.
  const WorldGaussians wb = bind(s.V, s.F, s.g, s.pose), wf = free_world(f);
  EXPECT_LT((wb.means - wf.means).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((wb.covs - wf.covs).cwiseAbs().maxCoeff(), 1e-9 * wb.covs.cwiseAbs().maxCoeff());
  EXPECT_LT((wb.opacity - wf.opacity).cwiseAbs().maxCoeff(), 1e-12);
  const Probe probe = random_probe(f.size(), 77);
  const FreeGaussians g = free_backward(f, probe.W);
  auto loss = [&] { return probe(free_world(f)); };
  check_entries("free.means", f.means, g.means, loss);
  check_entries("free.log_scale", f.log_scale, g.log_scale, loss);
  check_entries("free.rotation", f.rotation, g.rotation, loss);
  check_entries("free.opacity", f.opacity, g.opacity, loss);
  check_entries("free.colour", f.colour, g.colour, loss);
  FreeGaussians bad = f;
  bad.colour.resize(2, 3);
  EXPECT_THROW(free_world(bad), InputError);
}

}  // namespace
}  // namespace ratbody::splat
