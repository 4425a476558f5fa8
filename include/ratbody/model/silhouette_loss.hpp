// L_s, the silhouette loss (DESIGN.md, "Losses"): predicted surface points whose projections fall outside
// the rat's mask in a view are pulled back in. Differentiable through a distance transform of each view's
// mask (OpenCV), sampled bilinearly at the projected point:
//
//   L_s = (1 / |S|) Σ_{(j, v) ∈ S} D_v(π_v(x_j)),   D_v(u) = distance (pixels) from u to the mask of view v
//
// S: the (point, view) pairs where the point is in front of the camera. A projection outside the image is
// clamped to its border and the distance beyond the border added (so the gradient still points inwards).
// π_v is the Anipose/OpenCV camera: x_c = R X + t, pinhole with k1 k2 p1 p2 k3 distortion.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "ratbody/data/calibration.hpp"

namespace ratbody::model {

struct PinholeCamera {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  int width = 0, height = 0;

  static PinholeCamera from_calibration(const data::CameraCalibration& c);
  // Pixel coordinates (OpenCV: pixel centres at integers); J (if given) receives ∂(u, v)/∂X. False when the
  // point is not in front of the camera (z_c ≤ 1 mm): then nothing is written.
  bool project(const Eigen::Vector3d& X, Eigen::Vector2d& uv, Eigen::Matrix<double, 2, 3>* J = nullptr) const;
};

// One view: its camera and the distance transform of its mask (row-major height × width, pixels).
struct SilhouetteView {
  PinholeCamera camera;
  std::vector<float> distance;
  // mask: 8-bit, row-major, non-zero on the rat; its size must be the camera's.
  static SilhouetteView from_mask(const PinholeCamera& camera, const std::vector<unsigned char>& mask);
  // Reads an 8-bit PNG mask (InputError naming the file when it is missing, unreadable or of the wrong size).
  static SilhouetteView from_png(const PinholeCamera& camera, const std::string& path);
  // D at (u, v) and its gradient (bilinear, clamped to the image plus the distance beyond the border).
  double sample(const Eigen::Vector2d& uv, Eigen::Vector2d* grad = nullptr) const;
};

// L_s of one frame: points X (N×3, mm, world) seen by views; grad (if given) receives ∂L_s/∂X (N×3).
double silhouette_loss(const std::vector<SilhouetteView>& views, const Eigen::MatrixXd& X, Eigen::MatrixXd* grad = nullptr);

}  // namespace ratbody::model
