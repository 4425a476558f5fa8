// A frame's Gaussians in world space as a standard 3DGS .ply (the INRIA layout that splat viewers read: SuperSplat,
// antimatter15/splat, gsplat's and nerfstudio's viewers): binary little-endian float32, one vertex per Gaussian with
//   x y z  nx ny nz  f_dc_0 f_dc_1 f_dc_2  opacity  scale_0 scale_1 scale_2  rot_0 rot_1 rot_2 rot_3
// f_dc = (rgb − 0.5) / C0 (C0 = 0.28209479177387814, the degree-0 SH constant), opacity a logit, scales natural
// logs of the standard deviations (mm), rot the unit quaternion w x y z of the axes; normals 0. Gaussians with
// degree-1 SH colour (sh1) also have f_rest_0 … f_rest_8 after f_dc_2, channel-major as 3DGS writes them
// (f_rest_{3c + j} = coefficient j of channel c, evaluated on the world view direction); degree 0 has no f_rest.
// Written to a temporary name, then renamed.
#pragma once
#include <Eigen/Core>
#include <string>

#include "ratbody/splat/binding.hpp"

namespace ratbody::splat {

inline constexpr double kShC0 = 0.28209479177387814;

// What the file holds, one row per Gaussian.
struct PlyGaussians {
  Eigen::MatrixXd means;      // n×3, mm
  Eigen::MatrixXd log_scale;  // n×3
  Eigen::MatrixXd rotation;   // n×4, unit, w x y z
  Eigen::VectorXd opacity;    // n, logits
  Eigen::MatrixXd colour;     // n×3 RGB (with sh1: the DC part, 0.5 + C0·f_dc)
  Eigen::MatrixXd sh1;        // n×9 degree-1 coefficients (f_rest), or empty
  int size() const { return static_cast<int>(means.rows()); }
};

// Exact from the binding: R = F_f R(q), s = exp(σ)·k_f (no decomposition of Σ).
PlyGaussians ply_gaussians(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const BoundGaussians& g,
                           const Eigen::VectorXd& pose);
// From world Gaussians (free ones, the one-scene baseline): axes and scales by eigendecomposition of Σ (a
// proper rotation; standard deviations floored at 1e-6 mm).
PlyGaussians ply_gaussians(const WorldGaussians& w);

// The covariance of each Gaussian, n×6 upper triangle (xx xy xz yy yz zz), from its scales and rotation.
Eigen::MatrixXd covariances(const PlyGaussians& g);

void write_gaussians_ply(const std::string& path, const PlyGaussians& g);
// Strict: InputError naming the file and the element, property or byte count that is wrong. Reads files with
// these 17 float properties in any order (other float properties are skipped). f_rest_*: their count must be a
// multiple of 3 (K per channel, channel-major); the degree-1 part (f_rest_{cK + j}, j < 3) is read into sh1 and
// higher degrees are skipped.
PlyGaussians read_gaussians_ply(const std::string& path);

}  // namespace ratbody::splat
