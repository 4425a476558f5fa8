// The Voronoi (mixed) lumped mass matrix.
#pragma once
#include <Eigen/Sparse>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::geom {

// M (n×n diagonal), Meyer et al. 2003 "mixed Voronoi" areas, libigl's MASSMATRIX_TYPE_VORONOI:
// per face with area A,
//   non-obtuse:           M_ii += (1/8) (‖e_ij‖² cot γ_k + ‖e_ik‖² cot γ_j)   (the circumcentric Voronoi cell),
//   obtuse at corner i:   M_ii += A/2 and the other two corners A/4 each.
// Σ_i M_ii = total surface area.
Eigen::SparseMatrix<double> massmatrix(const Mesh& mesh);

}  // namespace ratbody::geom
