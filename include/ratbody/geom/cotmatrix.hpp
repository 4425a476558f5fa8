// The cotangent Laplacian.
#pragma once
#include <Eigen/Sparse>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::geom {

// L (n×n, symmetric, negative semi-definite, rows sum to 0), libigl's convention:
//   L_ij = ½ (cot α_ij + cot β_ij) for an edge ij, where α_ij, β_ij are the angles opposite the edge in its
//   (one or two) faces;  L_ii = −Σ_j L_ij.
// −uᵀ L u = Σ_edges L_ij (u_i − u_j)² is the Dirichlet energy ∫‖∇u‖² of the piecewise-linear u.
Eigen::SparseMatrix<double> cotmatrix(const Mesh& mesh);

// The per-face half cotangents C (m×3): C(f, c) = ½ cot of the angle at corner c of face f, i.e. the weight
// of the edge opposite corner c, between corners (c+1)%3 and (c+2)%3. cotmatrix sums these.
Eigen::MatrixXd cotangent_half_weights(const Mesh& mesh);

}  // namespace ratbody::geom
