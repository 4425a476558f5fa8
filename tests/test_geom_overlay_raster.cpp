// geom::project_points against OpenCV's projectPoints (the calibration's own model, all five distortion
// coefficients), the cut where the distortion polynomial folds back, and rasterize_projected's coverage and z-buffer.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>

#include "ratbody/geom/camera_projection.hpp"
#include "ratbody/geom/overlay_raster.hpp"

using namespace ratbody::geom;

namespace {

DistortedPinhole wide_camera() {
  DistortedPinhole c;
  c.width = 320, c.height = 240, c.fx = 190, c.fy = 185, c.cx = 161.3, c.cy = 118.7;
  c.distortion = {-0.21, 0.04, 0.0013, -0.0021, -0.003};
  c.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -0.8, 0.5).normalized()).toRotationMatrix();
  c.t = Eigen::Vector3d(12, -30, 420);
  return c;
}

}  // namespace

TEST(GeomOverlayRaster, ProjectionIsOpenCvsWithDistortion) {
  const DistortedPinhole c = wide_camera();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-150, 150);
  Eigen::MatrixXd V(200, 3);
  std::vector<cv::Point3d> X;
  for (int i = 0; i < V.rows(); ++i) {
    V.row(i) << u(rng), u(rng), u(rng);
    X.emplace_back(V(i, 0), V(i, 1), V(i, 2));
  }
  cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  cv::Mat dist(1, 5, CV_64F), R(3, 3, CV_64F), rvec, tvec = (cv::Mat_<double>(3, 1) << c.t.x(), c.t.y(), c.t.z());
  for (int i = 0; i < 5; ++i) dist.at<double>(i) = c.distortion[size_t(i)];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.at<double>(i, j) = c.R(i, j);
  cv::Rodrigues(R, rvec);
  std::vector<cv::Point2d> want;
  cv::projectPoints(X, rvec, tvec, K, dist, want);
  const Projection p = project_points(c, V);
  int usable = 0;
  for (int i = 0; i < V.rows(); ++i) {
    ASSERT_TRUE(p.usable[size_t(i)]) << i;  // all in front, within the polynomial's range
    EXPECT_NEAR(p.pixels(i, 0), want[size_t(i)].x, 1e-6) << i;
    EXPECT_NEAR(p.pixels(i, 1), want[size_t(i)].y, 1e-6) << i;
    EXPECT_NEAR(p.camera(i, 2), (c.R * V.row(i).transpose() + c.t).z(), 1e-9);
    ++usable;
  }
  EXPECT_EQ(usable, 200);
}

TEST(GeomOverlayRaster, PointsBehindOrWherePolynomialFoldsAreNotUsable) {
  // 1 + 3 k1 r² = 0 at r² = 1/0.75: beyond r ≈ 1.155 a larger angle would land nearer the centre.
  const std::array<double, 5> d = {-0.25, 0, 0, 0, 0};
  EXPECT_NEAR(monotonic_radius(d), std::sqrt(1 / 0.75), 2e-3);
  EXPECT_TRUE(std::isinf(monotonic_radius({0, 0, 0.01, 0.01, 0})));  // tangential only: no radial fold
  DistortedPinhole c;
  c.width = 100, c.height = 100, c.fx = c.fy = 50, c.cx = c.cy = 49.5;
  c.distortion = d;
  Eigen::MatrixXd V(3, 3);
  V << 1.0, 0, 100,   // r = 0.01
      150, 0, 100,    // r = 1.5: folded
      0, 0, -100;     // behind
  const Projection p = project_points(c, V);
  EXPECT_TRUE(p.usable[0]);
  EXPECT_FALSE(p.usable[1]);
  EXPECT_FALSE(p.usable[2]);
  EXPECT_TRUE(std::isnan(p.pixels(1, 0)) && std::isnan(p.pixels(2, 1)));
}

TEST(GeomOverlayRaster, NearerSurfaceWinsAndCoverageFollowsPixelCentres) {
  DistortedPinhole c;  // identity pose, plain pinhole: u = 128 x / z + 50 (every value below is exact in binary)
  c.width = 100, c.height = 100, c.fx = c.fy = 128, c.cx = c.cy = 50;
  // A square facing the camera at z = 256 over pixels 18..34, and a larger triangle behind it at z = 512 whose
  // corners project to (-14, -14), (114, -14), (-14, 114): its hypotenuse is u + v = 100.
  Eigen::MatrixXd V(7, 3);
  V << -64, -64, 256, -32, -64, 256, -32, -32, 256, -64, -32, 256,
      -256, -256, 512, 256, -256, 512, -256, 256, 512;
  Eigen::MatrixXi F(3, 3);
  F << 4, 5, 6, 0, 1, 2, 0, 2, 3;
  const SurfaceLayer L = rasterize_projected(project_points(c, V), F, 100, 100);
  // Pixel centres 18..34 inclusive lie in the square: 17 x 17 pixels, all of faces 1 or 2 at depth 256.
  int square = 0;
  for (int y = 18; y <= 34; ++y)
    for (int x = 18; x <= 34; ++x) {
      const size_t k = size_t(y) * 100 + x;
      square += L.face[k] == 1 || L.face[k] == 2;
      EXPECT_FLOAT_EQ(L.depth[k], 256.0f) << x << "," << y;
    }
  EXPECT_EQ(square, 17 * 17);
  EXPECT_NE(L.face[size_t(35) * 100 + 26], 1);  // just below the square: the far triangle
  // The far triangle shows beside the square, not through it; the square faces the camera almost squarely.
  EXPECT_EQ(L.face[size_t(10) * 100 + 10], 0);
  EXPECT_FLOAT_EQ(L.depth[size_t(10) * 100 + 10], 512.0f);
  EXPECT_GT(L.facing[size_t(26) * 100 + 26], 0.95f);
  EXPECT_TRUE(L.covered(60, 39));   // u + v = 99
  EXPECT_FALSE(L.covered(60, 41));  // 101
  EXPECT_FALSE(L.covered(99, 99));
  EXPECT_TRUE(std::isinf(L.depth[size_t(99) * 100 + 99]));
}
