// A frame's Gaussians in world space as a standard 3DGS .ply (the INRIA layout that splat viewers read: SuperSplat,
// antimatter15/splat, gsplat's and nerfstudio's viewers): binary little-endian float32, one vertex per Gaussian with
//   x y z  nx ny nz  f_dc_0 f_dc_1 f_dc_2  opacity  scale_0 scale_1 scale_2  rot_0 rot_1 rot_2 rot_3
// f_dc = (rgb − 0.5) / C0 (C0 = 0.28209479177387814, the degree-0 SH constant), opacity a logit, scales natural
// logs of the standard deviations (mm), rot the unit quaternion w x y z of the axes; normals 0; no f_rest (SH
// degree 0: GaussianRat's colour is RGB). Written to a temporary name, then renamed.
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
  Eigen::MatrixXd colour;     // n×3 RGB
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
// these 17 float properties in any order (other float properties, such as f_rest_*, are skipped).
PlyGaussians read_gaussians_ply(const std::string& path);

}  // namespace ratbody::splat
