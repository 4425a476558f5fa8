// A calibrated camera's projection: pinhole intrinsics with OpenCV's five distortion coefficients (k1 k2 p1 p2 k3,
// the model of Anipose's calibration.toml and cv::projectPoints), world -> camera x = R X + t, OpenCV axes (x right,
// y down, z forward). Used to draw predicted surfaces over a lab's own video frames and to render new views.
#pragma once
#include <Eigen/Core>
#include <array>
#include <vector>

namespace ratbody::geom {

struct DistortedPinhole {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0, skew = 0;  // skew: the matrix's (0, 1) entry
  std::array<double, 5> distortion{};               // k1 k2 p1 p2 k3; all 0: a plain pinhole
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// Points projected through a camera. `usable[i]` is false for a point behind the near plane or outside the
// distortion polynomial's trustworthy range (beyond the radius where the distorted radius stops growing, the
// polynomial folds far-off points back into the image); its pixel is then NaN.
struct Projection {
  Eigen::MatrixXd camera;  // n×3, camera-frame coordinates (mm)
  Eigen::MatrixXd pixels;  // n×2, (u, v): pixel centres at integers (OpenCV's convention)
  std::vector<bool> usable;
};

// V: n×3 world points. near: mm along the optical axis.
Projection project_points(const DistortedPinhole& camera, const Eigen::MatrixXd& V, double near = 1.0);

// The undistorted radius (of x/z, y/z) up to which the radial part r (1 + k1 r² + k2 r⁴ + k3 r⁶) keeps growing
// (searched up to 10, about 84° off axis); +inf when the camera has no radial distortion.
double monotonic_radius(const std::array<double, 5>& distortion);

// A camera at `eye` looking at `target`, +z up on screen (a view from straight above or below uses +y),
// no distortion; the intrinsics are the ones given.
DistortedPinhole look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, int width, int height, double fx,
                         double fy, double cx, double cy);

}  // namespace ratbody::geom
