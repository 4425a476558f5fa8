// Positional features of points on the canonical surface S̃ (DESIGN.md, "Network"): sinusoids of their
// Laplace–Beltrami coordinates.
//
//   φ̂_i(p) = φ_i(p) / max_v |φ_i(v)|      i = 1 … E   (φ_0 is constant and carries nothing; φ̂ ∈ [−1, 1])
//   features(p) = [ sin(2^l π φ̂_i(p)), cos(2^l π φ̂_i(p)) ]   for l = 0 … L−1, i = 1 … E
// ordered l-major, then i, then (sin, cos): 2·L·E features. Defaults E = 16, L = 2: 64 features.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::model {

struct PositionalEncodingConfig {
  int eigenfunctions = 16;  // E
  int frequencies = 2;      // L
  int features() const { return 2 * eigenfunctions * frequencies; }
};

// φ̂ of every point (one row of E per point): the input of the positional_encoding kernel
// (Backend::positional_encoding), which the model uses; positional_features below is its double definition.
Eigen::MatrixXd positional_coordinates(const Eigen::MatrixXd& eigenvectors, const Eigen::MatrixXi& faces,
                                       const std::vector<geom::SurfacePoint>& points, const PositionalEncodingConfig& c);

// eigenvectors: n×k per-vertex Laplace–Beltrami eigenfunctions (k ≥ E + 1; column 0 is φ_0).
// Returns one row of features per point.
Eigen::MatrixXd positional_features(const Eigen::MatrixXd& eigenvectors, const Eigen::MatrixXi& faces,
                                    const std::vector<geom::SurfacePoint>& points, const PositionalEncodingConfig& c);

}  // namespace ratbody::model
