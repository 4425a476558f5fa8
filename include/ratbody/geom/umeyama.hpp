// Similarity transforms between point sets.
#pragma once
#include <Eigen/Core>

namespace ratbody::geom {

// x ↦ s R x + t, s > 0, R ∈ SO(3).
struct Similarity {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::MatrixXd apply(const Eigen::MatrixXd& points) const;  // k×3 → k×3
};

// argmin_{s,R,t} Σ_i ‖s R src_i + t − dst_i‖² (Umeyama 1991, via Eigen::umeyama); src, dst: k×3, k >= 3 and
// not collinear (InputError otherwise). with_scale = false fixes s = 1.
Similarity umeyama_similarity(const Eigen::MatrixXd& src, const Eigen::MatrixXd& dst, bool with_scale = true);

}  // namespace ratbody::geom
