// GaussianRat's cameras and images (splat/camera.hpp): pinhole from a calibration, undistortion against the
// OpenCV distortion model written out by hand, scaling, strict image reading.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <functional>
#include <unistd.h>

#include "ratbody/atomic_file.hpp"
#include "ratbody/error.hpp"
#include "ratbody/splat/camera.hpp"

namespace ratbody::splat {
namespace {
namespace fs = std::filesystem;

data::CameraCalibration camera(std::array<double, 5> dist) {
  data::CameraCalibration c;
  c.name = "cam_test";
  c.width = 320;
  c.height = 240;
  c.matrix = {{{300, 0, 161.5}, {0, 310, 118.25}, {0, 0, 1}}};
  c.distortions = dist;
  c.rotation = {0.1, -0.2, 0.05};
  c.translation = {5, -10, 400};
  return c;
}

// OpenCV's 5-parameter model (k1 k2 p1 p2 k3), written out: the pixel of a camera-frame point.
std::array<double, 2> distorted_pixel(const data::CameraCalibration& c, const Eigen::Vector3d& xc) {
  const double x = xc.x() / xc.z(), y = xc.y() / xc.z(), r2 = x * x + y * y;
  const auto& d = c.distortions;
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  return {c.matrix[0][0] * xd + c.matrix[0][2], c.matrix[1][1] * yd + c.matrix[1][2]};
}

Eigen::Matrix3d rotation(const data::CameraCalibration& c) {
  const Eigen::Vector3d r(c.rotation[0], c.rotation[1], c.rotation[2]);
  return Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix();
}

// Blobs (Gaussian, σ 1.2 px) at `pixels` on a black image.
Image blobs(int w, int h, const std::vector<std::array<double, 2>>& pixels) {
  Image im{w, h, std::vector<float>(size_t(w) * h * 3, 0.0f)};
  for (const auto& p : pixels)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double d2 = (x - p[0]) * (x - p[0]) + (y - p[1]) * (y - p[1]);
        if (d2 > 64) continue;
        for (int c = 0; c < 3; ++c) im.rgb[(size_t(y) * w + x) * 3 + c] += float(std::exp(-d2 / (2 * 1.44)));
      }
  return im;
}

// Intensity centroid of channel 0 within radius 5 of `near`.
std::array<double, 2> centroid(const Image& im, const std::array<double, 2>& near) {
  double sx = 0, sy = 0, s = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      if ((x - near[0]) * (x - near[0]) + (y - near[1]) * (y - near[1]) > 25) continue;
      const double v = im.rgb[(size_t(y) * im.width + x) * 3];
      sx += v * x, sy += v * y, s += v;
    }
  return {sx / s, sy / s};
}

std::vector<Eigen::Vector3d> world_points(const data::CameraCalibration& c) {
  // Points spread over the view, placed in the camera frame and taken to the world.
  std::vector<Eigen::Vector3d> out;
  const Eigen::Matrix3d R = rotation(c);
  const Eigen::Vector3d t(c.translation[0], c.translation[1], c.translation[2]);
  for (double u : {-0.3, 0.0, 0.3})
    for (double v : {-0.25, 0.0, 0.2}) {
      const Eigen::Vector3d xc(u * 450, v * 450, 450);
      out.push_back(R.transpose() * (xc - t));
    }
  return out;
}

TEST(SplatCamera, PinholeOfAnUndistortedCameraIsTheCalibration) {
  const auto c = camera({0, 0, 0, 0, 0});
  const CameraView view(c, "test.toml");
  EXPECT_FALSE(view.distorted());
  const PinholeCamera& p = view.pinhole();
  EXPECT_EQ(p.width, 320u);
  EXPECT_EQ(p.height, 240u);
  EXPECT_EQ(p.fx, 300);
  EXPECT_EQ(p.fy, 310);
  EXPECT_EQ(p.cx, 161.5);
  EXPECT_EQ(p.cy, 118.25);
  // The Jacobian clamp of the full image, which crops of this pinhole (train's, render's) keep; pinhole_of's too.
  EXPECT_DOUBLE_EQ(p.clamp_x.lo, -(161.5 + 0.5 + 48) / 300);
  EXPECT_DOUBLE_EQ(p.clamp_x.hi, (319.5 - 161.5 + 48) / 300);
  EXPECT_DOUBLE_EQ(p.clamp_y.lo, -(118.25 + 0.5 + 36) / 310);
  EXPECT_DOUBLE_EQ(p.clamp_y.hi, (239.5 - 118.25 + 36) / 310);
  EXPECT_EQ(pinhole_of(c).clamp_x.lo, p.clamp_x.lo);
  EXPECT_EQ(pinhole_of(c).clamp_y.hi, p.clamp_y.hi);
  const Eigen::Matrix3d R = rotation(c);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(p.R[3 * i + j], R(i, j), 1e-12);
  for (const auto& X : world_points(c)) {
    const Eigen::Vector3d xc = R * X + Eigen::Vector3d(5, -10, 400);
    const auto want = distorted_pixel(c, xc);
    const auto got = project(p, {X.x(), X.y(), X.z()});
    EXPECT_NEAR(got[0], want[0], 1e-9);
    EXPECT_NEAR(got[1], want[1], 1e-9);
  }
  // The image passes unchanged.
  const Image im = blobs(320, 240, {{100, 100}});
  EXPECT_EQ(view.undistort(im, "im.png").rgb, im.rgb);
}

TEST(SplatCamera, UndistortedImagesFollowThePinhole) {
  const auto c = camera({-0.25, 0.08, 0.001, -0.0015, 0.0});
  const CameraView view(c, "test.toml");
  ASSERT_TRUE(view.distorted());
  const Eigen::Matrix3d R = rotation(c);
  std::vector<std::array<double, 2>> src;
  const auto X = world_points(c);
  for (const auto& x : X) src.push_back(distorted_pixel(c, R * x + Eigen::Vector3d(5, -10, 400)));
  const Image und = view.undistort(blobs(320, 240, src), "im.png");
  ASSERT_EQ(und.width, 320);
  double worst = 0, moved = 0;
  for (size_t i = 0; i < X.size(); ++i) {
    const auto want = project(view.pinhole(), {X[i].x(), X[i].y(), X[i].z()});
    const auto got = centroid(und, want);
    worst = std::max(worst, std::hypot(got[0] - want[0], got[1] - want[1]));
    moved = std::max(moved, std::hypot(src[i][0] - want[0], src[i][1] - want[1]));
  }
  EXPECT_LT(worst, 0.25) << "blob centroids off the pinhole projection";
  EXPECT_GT(moved, 3.0) << "the distortion should move the corner points by pixels";
  // At half resolution: the same points, pixel centres kept.
  const CameraView half(c, {.scale = 0.5}, "test.toml");
  EXPECT_EQ(half.pinhole().width, 160u);
  EXPECT_NEAR(half.pinhole().fx, view.pinhole().fx * 0.5, 1e-12);
  EXPECT_NEAR(half.pinhole().cx, (view.pinhole().cx + 0.5) * 0.5 - 0.5, 1e-12);
  const Image und2 = half.undistort(blobs(320, 240, src), "im.png");
  ASSERT_EQ(und2.width, 160);
  ASSERT_EQ(und2.height, 120);
  for (size_t i = 0; i < X.size(); ++i) {
    const auto want = project(half.pinhole(), {X[i].x(), X[i].y(), X[i].z()});
    const auto got = centroid(und2, want);
    EXPECT_LT(std::hypot(got[0] - want[0], got[1] - want[1]), 0.25) << i;
  }
}

TEST(SplatCamera, BadInputNamesTheFileOrCamera) {
  auto expect_error = [](const std::function<void()>& f, const std::string& needle) {
    try {
      f();
      ADD_FAILURE() << "no error; expected one naming " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  const auto c = camera({0, 0, 0, 0, 0});
  const CameraView view(c, "test.toml");
  expect_error([&] { view.undistort(blobs(321, 240, {}), "images/s/cam/000001.png"); }, "images/s/cam/000001.png");
  data::Calibration cal;
  cal.cameras = {c};
  expect_error([&] { find_camera(cal, "cam_9", "calibration.toml"); }, "cam_9");
  EXPECT_EQ(&find_camera(cal, "cam_test", "calibration.toml"), &cal.cameras[0]);
  auto bad = c;
  bad.matrix[0][0] = 0;
  expect_error([&] { CameraView v(bad, "calibration.toml"); }, "calibration.toml");
  expect_error([&] { CameraView v(c, {.scale = 2}, "calibration.toml"); }, "scale");

  const fs::path dir = fs::temp_directory_path() / ("ratbody_splat_camera_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Image im = blobs(32, 24, {{10, 12}});
  for (size_t i = 0; i < im.rgb.size(); i += 3) im.rgb[i + 1] *= 0.5f, im.rgb[i + 2] = 0.25f;
  const std::string png = (dir / "a.png").string();
  write_png(png, im);
  const Image back = read_image(png, 32, 24);
  ASSERT_EQ(back.rgb.size(), im.rgb.size());
  for (size_t i = 0; i < im.rgb.size(); ++i) EXPECT_NEAR(back.rgb[i], std::clamp(im.rgb[i], 0.0f, 1.0f), 0.5f / 255 + 1e-6);
  EXPECT_FALSE(fs::exists(ratbody::temporary_path(png)));
  expect_error([&] { read_image(png, 64, 48); }, png);
  expect_error([&] { read_image((dir / "none.png").string()); }, "none.png");
  const auto mask = read_mask(png, 32, 24);
  EXPECT_EQ(mask[12 * 32 + 10], 1.0f);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ratbody::splat
