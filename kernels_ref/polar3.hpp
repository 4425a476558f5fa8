// polar3: the rotation factor of a 3×3 matrix (the CPU reference of the ARAP local step's core).
//
// R = argmin_{R ∈ SO(3)} ‖R − A‖_F  =  U diag(1, 1, det(U Vᵀ)) Vᵀ  for A = U Σ Vᵀ.
// Always returns a rotation (RᵀR = I to rounding, det R = +1), also for det A < 0 (the smallest singular
// direction is flipped), rank-deficient A (any completing rotation; A = 0 gives I) and badly scaled A.
//
// Method, written to port to GLSL line by line (fixed loop counts, selects instead of data-dependent branches):
//   1. B = A / max|a_ij|, V = I                (scale invariance; no overflow or underflow)
//   2. kPolarSweeps one-sided (Hestenes) Jacobi sweeps over column pairs (0,1), (0,2), (1,2): rotate columns
//      p, q of B and V by the angle t = sgn ζ / (|ζ| + √(ζ²+1)), ζ = (‖b_q‖² − ‖b_p‖²) / 2 b_p·b_q (skipped when
//      b_p·b_q ≈ 0) → B = A V with orthogonal columns, V ∈ SO(3). AᵀA is never formed, so small singular
//      values keep their relative accuracy.
//   3. sort B's columns by length, descending, by three compare-exchanges (negating one column per swap, of B
//      and V alike, so det V stays +1)
//   4. QR of B by three Givens rotations (rows 0/1, 0/2 on column 0, rows 1/2 on column 1), each
//      c = a/r, s = b/r with r = √(a² + b²) and (c, s) = (1, 0) when r ≈ 0 → B = U T, U ∈ SO(3), T upper
//      triangular with T_00, T_11 ≥ 0 and sgn T_22 = sgn det A  (McAdams et al. 2011, "Computing the SVD of
//      3×3 matrices with minimal branching", without the quaternion approximations)
//   5. R = U Vᵀ.
// Matrices are row-major arrays of 9: a[3 * row + col].
#pragma once

namespace ratbody::ref {

inline constexpr int kPolarSweeps = 4;  // 3 leaves errors ~1e-5 on random matrices, 4 reaches rounding (measured, 2e5 samples)

template <class T>
void polar3(const T a[9], T r[9]);

}  // namespace ratbody::ref
