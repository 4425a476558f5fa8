// The RatDome: its 15 equilateral faces of 400 mm, cameras at the face centres that see the dome centre, and
// the Anipose calibration.toml reader/writer (byte-exact round trip of real files, strict errors).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/files.hpp"
#include "ratbody/error.hpp"
#include "ratbody/data/calibration.hpp"
#include "sim/dome.hpp"

using namespace ratbody;
using namespace ratbody::sim;
using namespace ratbody::data;
using ratbody::test::read_file;

TEST(SimDome, FifteenEquilateralFacesOf400mmOnTheFloor) {
  auto faces = ratdome_faces(400.0);
  ASSERT_EQ(faces.size(), 15u);
  int on_floor_edges = 0;
  double zmax = 0;
  for (const auto& f : faces) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR((f.v[k] - f.v[(k + 1) % 3]).norm(), 400.0, 1e-9);
      EXPECT_GE(f.v[k].z(), -1e-9);
      zmax = std::max(zmax, f.v[k].z());
      if (std::abs(f.v[k].z()) < 1e-9 && std::abs(f.v[(k + 1) % 3].z()) < 1e-9) ++on_floor_edges;
    }
    EXPECT_NEAR((f.centre - (f.v[0] + f.v[1] + f.v[2]) / 3).norm(), 0, 1e-9);
  }
  EXPECT_EQ(on_floor_edges, 5);  // the open pentagonal base
  // Gyroelongated pentagonal pyramid: antiprism height + pyramid height.
  double R = 400 / (2 * std::sin(M_PI / 5));
  double h = std::sqrt(400.0 * 400 - std::pow(2 * R * std::sin(M_PI / 10), 2)), hp = std::sqrt(400.0 * 400 - R * R);
  EXPECT_NEAR(zmax, h + hp, 1e-9);
  // Closed but for the base: every non-floor edge is shared by exactly two faces.
  int shared = 0;
  for (size_t a = 0; a < faces.size(); ++a)
    for (size_t b = a + 1; b < faces.size(); ++b) {
      int common = 0;
      for (const auto& p : faces[a].v)
        for (const auto& q : faces[b].v) common += (p - q).norm() < 1e-6;
      shared += common == 2;
    }
  EXPECT_EQ(shared, (15 * 3 - 5) / 2);
}

TEST(SimDome, EveryCameraSitsOnAFaceAndSeesTheCentre) {
  auto cams = ratdome_cameras(640, 480);
  auto faces = ratdome_faces();
  ASSERT_EQ(cams.size(), 15u);
  Eigen::Vector3d centre = ratdome_centre();
  for (size_t i = 0; i < cams.size(); ++i) {
    const Camera& c = cams[i];
    EXPECT_NEAR((c.centre() - faces[i].centre).norm(), 0, 1e-9) << c.name;
    EXPECT_NEAR((c.R * c.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
    EXPECT_NEAR(c.R.determinant(), 1.0, 1e-12);
    Eigen::Vector2d px;
    ASSERT_TRUE(c.project(centre, px)) << c.name;
    EXPECT_NEAR(px.x(), c.cx, 1e-6) << c.name;  // on the optical axis
    EXPECT_NEAR(px.y(), c.cy, 1e-6) << c.name;
    // A floor point at the tube's centre is in view too (the rat is there).
    EXPECT_TRUE(c.project(Eigen::Vector3d(0, 0, 0), px)) << c.name;
  }
}

TEST(SimDome, AniposeCalibrationRoundTripsRealFilesByteForByte) {
  for (const char* name : {"calibration_7cam.toml", "calibration_12cam.toml"}) {
    std::string path = std::string(RATBODY_SHARED_DIR) + "/fixtures/anipose/" + name;
    std::string text = read_file(path);
    Calibration c = read_calibration(path);
    EXPECT_EQ(format_calibration(c), text) << name;
    EXPECT_EQ(c.cameras[0].width, 1440);
    EXPECT_EQ(c.metadata.count("error"), 1u);
  }
  Calibration c = read_calibration(std::string(RATBODY_SHARED_DIR) + "/fixtures/anipose/calibration_7cam.toml");
  EXPECT_EQ(c.cameras.size(), 7u);
  EXPECT_EQ(c.cameras[1].name, "cam091");
  EXPECT_DOUBLE_EQ(c.cameras[1].translation[2], 1478.8177605708502);
  EXPECT_DOUBLE_EQ(c.cameras[1].matrix[0][0], 1935.9928441823383);
}

TEST(SimDome, DomeCalibrationRoundTripsThroughTheFile) {
  auto cams = ratdome_cameras(160, 120);
  auto dir = std::filesystem::temp_directory_path() / ("ratbody_test_sim_dome_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::string path = (dir / "calibration.toml").string();
  write_calibration(path, to_calibration(cams));
  auto back = from_calibration(read_calibration(path));
  ASSERT_EQ(back.size(), cams.size());
  for (size_t i = 0; i < cams.size(); ++i) {
    EXPECT_EQ(back[i].name, cams[i].name);
    EXPECT_NEAR((back[i].R - cams[i].R).norm(), 0, 1e-12);
    EXPECT_NEAR((back[i].t - cams[i].t).norm(), 0, 1e-9);
    Eigen::Vector2d a, b;
    Eigen::Vector3d X(10, -20, 30);
    ASSERT_TRUE(cams[i].project(X, a));
    ASSERT_TRUE(back[i].project(X, b));
    EXPECT_NEAR((a - b).norm(), 0, 1e-9);
  }
  std::filesystem::remove_all(dir);
}

TEST(SimDome, MalformedCalibrationNamesFileAndLine) {
  std::string good = read_file(std::string(RATBODY_SHARED_DIR) + "/fixtures/anipose/calibration_7cam.toml");
  auto expect_error = [](const std::string& text, const std::string& needle) {
    try {
      parse_calibration(text, "c.toml");
      ADD_FAILURE() << "no error for " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  expect_error(replace("size = [ 1440, 1080,]", "size = [ 1440, x,]"), "c.toml:3: 'x' is not a number");
  expect_error(replace("size = [ 1440, 1080,]", "size = [ 1440,]"), "c.toml:3: [cam_0] size: expected an array of 2");
  expect_error(replace("rotation = [ -0.0017222068652836759,", "rotation = [ "), "c.toml:6: [cam_0] rotation");
  expect_error(replace("name = \"cam088\"", "nmae = \"cam088\""), "c.toml: [cam_0] has no 'name'");
  expect_error(replace("[cam_1]", "[cam_7]"), "c.toml: table [cam_7] is not [cam_1]");
  expect_error(replace("[cam_1]", "[cam_1"), "c.toml:9: malformed table header");
  expect_error(replace("translation = [ 2.5", "translation = [ 2.5 3"), "c.toml:7:");
}
