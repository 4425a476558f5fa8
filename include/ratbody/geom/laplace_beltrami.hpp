// Laplace–Beltrami eigenfunctions: the positional encoding of points on the canonical surface.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "ratbody/geom/mesh.hpp"

namespace ratbody::geom {

struct LaplaceBeltramiBasis {
  Eigen::VectorXd eigenvalues;   // k, ascending, λ_0 ≈ 0; units 1/mm²
  Eigen::MatrixXd eigenvectors;  // n×k, column i is φ_i at the vertices
};

// The first k eigenpairs of the generalised problem  −L φ = λ M φ  (L = cotmatrix, M = massmatrix), by
// shift-invert Lanczos (Spectra::SymGEigsShiftSolver) around σ = −ε (just below 0, so −L − σM is SPD and its
// sparse Cholesky factor exists):
//   * eigenvectors are M-orthonormal: Φᵀ M Φ = I (re-orthonormalised after Lanczos);
//   * sign convention: each φ_i is made positive at the first vertex (lowest index) where
//     |φ_i| >= 1e-3 max|φ_i|. Within a repeated eigenvalue (a sphere's l ≥ 1) the basis of the eigenspace is
//     whatever Lanczos returns (deterministic, since Spectra's start vector is seeded), not canonical.
// InputError when k < 1, k ≥ n, or the solver does not converge.
LaplaceBeltramiBasis laplace_beltrami_basis(const Mesh& mesh, int k = 32);

// φ(p) = Σ_a β_a φ(F(face, a)) for points on the mesh: rows of the result are the points' coordinates (k).
Eigen::MatrixXd interpolate_on_surface(const Eigen::MatrixXd& per_vertex, const Eigen::MatrixXi& F,
                                       const std::vector<SurfacePoint>& points);

}  // namespace ratbody::geom
