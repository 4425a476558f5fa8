// The RatDome: a gyroelongated pentagonal pyramid (a pentagonal antiprism with a pentagonal pyramid on top)
// of equilateral triangles, its open base on the floor (z = 0), one camera at the centre of each of its 15
// faces, each looking at the dome centre. Cameras are pinhole + OpenCV distortion, world -> camera x = R X + t,
// OpenCV axes (x right, y down, z forward).
#pragma once
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "ratbody/data/calibration.hpp"

namespace ratbody::sim {

struct DomeFace {
  std::array<Eigen::Vector3d, 3> v;
  Eigen::Vector3d centre;
};

std::vector<DomeFace> ratdome_faces(double edge_mm = 400.0);
// The dome centre: on the vertical axis, half way up the antiprism.
Eigen::Vector3d ratdome_centre(double edge_mm = 400.0);

struct Camera {
  std::string name;
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 5> dist{};  // k1 k2 p1 p2 k3
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d centre() const { return -R.transpose() * t; }
  Eigen::Vector3d to_camera(const Eigen::Vector3d& X) const { return R * X + t; }
  // Pixel of a camera-frame point (z > 0), distortion applied.
  Eigen::Vector2d pixel(const Eigen::Vector3d& xc) const;
  // False when behind the camera or outside the image.
  bool project(const Eigen::Vector3d& X, Eigen::Vector2d& px) const;
};

// GoPro HERO10-like intrinsics at width x height (4:3 wide field, about 100 degrees across, mild barrel).
std::vector<Camera> ratdome_cameras(int width, int height, double edge_mm = 400.0);

data::Calibration to_calibration(const std::vector<Camera>& cams);
std::vector<Camera> from_calibration(const data::Calibration& c);

}  // namespace ratbody::sim
