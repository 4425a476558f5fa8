// polar3: the rotation factor of a 3×3 matrix (the CPU reference of the ARAP local step's core).
//
// R = argmin_{R ∈ SO(3)} ‖R − A‖_F  =  U diag(1, 1, det(U Vᵀ)) Vᵀ  for A = U Σ Vᵀ.
// Always returns a rotation (RᵀR = I to rounding, det R = +1), also for det A < 0 (the smallest singular
// direction is flipped), rank-deficient A (any completing rotation; A = 0 gives I) and badly scaled A.
//
// Method, written to port to GLSL line by line (fixed loop counts, selects instead of data-dependent branches):
//   1. A ← A / max|a_ij|                       (scale invariance; avoids over/underflow of AᵀA)
//   2. S = AᵀA, V = I; kPolarSweeps cyclic Jacobi sweeps over (0,1), (0,2), (1,2) → S ≈ Vᵀ diag(σ²) V
//      (rotation angle from t = sgn θ / (|θ| + √(θ²+1)), θ = (S_qq − S_pp) / 2S_pq; skipped when S_pq ≈ 0)
//   3. sort σ² descending by three compare-exchanges of V's columns, negating one column per swap (det V = +1)
//   4. B = A V; QR of B by three Givens rotations (rows 0/1, 0/2 on column 0, rows 1/2 on column 1), each
//      c = a/r, s = b/r with r = √(a² + b²) and (c, s) = (1, 0) when r ≈ 0 → B = U T, U ∈ SO(3), T upper
//      triangular with T_00, T_11 ≥ 0 and sgn T_22 = sgn det A  (McAdams et al. 2011, "Computing the SVD of
//      3×3 matrices with minimal branching", without the quaternion approximations)
//   5. R = U Vᵀ.
// Matrices are row-major arrays of 9: a[3 * row + col].
#pragma once

namespace ratbody::ref {

inline constexpr int kPolarSweeps = 6;

template <class T>
void polar3(const T a[9], T r[9]);

}  // namespace ratbody::ref
