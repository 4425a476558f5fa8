// polar3: the rotation factor of a 3×3 matrix, a line-by-line port of kernels_ref/polar3.cpp (see there for
// the method: scaled one-sided Jacobi, sort by compare-exchange, QR by Givens rotations, R = U Vᵀ). Fixed loop
// counts (unrolled) and selects only. Matrices are row-major arrays of 9 in private globals (pB, pV, pU):
// arrays are not passed to functions (docs/kernels.md).
const int kPolarSweeps = 4;  // kernels_ref/polar3.hpp
const float kFloatMin = 1.17549435e-38;
const float kFloatEps = 1.1920929e-7;

float pB[9], pV[9], pU[9];

void polar_jacobi(int p, int q) {
  const float tiny = kFloatMin * 16.0;
  float alpha = 0.0, beta = 0.0, gamma = 0.0;
  [[unroll]] for (int k = 0; k < 3; ++k) {
    alpha += pB[3 * k + p] * pB[3 * k + p];
    beta += pB[3 * k + q] * pB[3 * k + q];
    gamma += pB[3 * k + p] * pB[3 * k + q];
  }
  const bool skip = abs(gamma) <= kFloatEps * 1e-3 * (alpha + beta) + tiny;
  const float tau = beta - alpha, g2 = 2.0 * gamma;
  const float sgn = ((tau >= 0.0) == (gamma >= 0.0)) ? 1.0 : -1.0;
  const float t = sgn * abs(g2) / (skip ? 1.0 : abs(tau) + sqrt(tau * tau + g2 * g2));
  const float c = skip ? 1.0 : 1.0 / sqrt(t * t + 1.0);
  const float s = skip ? 0.0 : t * c;
  [[unroll]] for (int k = 0; k < 3; ++k) {
    const float bp = pB[3 * k + p], bq = pB[3 * k + q];
    pB[3 * k + p] = c * bp - s * bq;
    pB[3 * k + q] = s * bp + c * bq;
    const float vp = pV[3 * k + p], vq = pV[3 * k + q];
    pV[3 * k + p] = c * vp - s * vq;
    pV[3 * k + q] = s * vp + c * vq;
  }
}

void polar_sort_pair(int i, int j) {
  float ni = 0.0, nj = 0.0;
  [[unroll]] for (int k = 0; k < 3; ++k) {
    ni += pB[3 * k + i] * pB[3 * k + i];
    nj += pB[3 * k + j] * pB[3 * k + j];
  }
  const bool swap = nj > ni;
  [[unroll]] for (int k = 0; k < 3; ++k) {
    const float bi = pB[3 * k + i], bj = pB[3 * k + j];
    pB[3 * k + i] = swap ? bj : bi;
    pB[3 * k + j] = swap ? -bi : bj;
    const float vi = pV[3 * k + i], vj = pV[3 * k + j];
    pV[3 * k + i] = swap ? vj : vi;
    pV[3 * k + j] = swap ? -vi : vj;
  }
}

void polar_givens(int p, int q, int col) {
  const float a = pB[3 * p + col], b = pB[3 * q + col];
  const float rr = a * a + b * b;
  const bool ok = rr > kFloatMin * 1e4;
  const float inv = 1.0 / sqrt(ok ? rr : 1.0);
  const float c = ok ? a * inv : 1.0, s = ok ? b * inv : 0.0;
  [[unroll]] for (int k = 0; k < 3; ++k) {
    const float bp = pB[3 * p + k], bq = pB[3 * q + k];
    pB[3 * p + k] = c * bp + s * bq;
    pB[3 * q + k] = -s * bp + c * bq;
    const float up = pU[3 * k + p], uq = pU[3 * k + q];
    pU[3 * k + p] = c * up + s * uq;
    pU[3 * k + q] = -s * up + c * uq;
  }
}

// A (row-major: A[r][c] = a[r][c]) → the closest rotation, also row-major.
mat3 polar3(mat3 a) {
  float scale = 0.0;
  [[unroll]] for (int r = 0; r < 3; ++r) [[unroll]] for (int c = 0; c < 3; ++c) scale = max(scale, abs(a[r][c]));
  const float inv_scale = (scale > 0.0 && !isinf(scale) && !isnan(scale)) ? 1.0 / scale : 0.0;
  [[unroll]] for (int r = 0; r < 3; ++r) [[unroll]] for (int c = 0; c < 3; ++c) {
    pB[3 * r + c] = a[r][c] * inv_scale;
    pV[3 * r + c] = r == c ? 1.0 : 0.0;
    pU[3 * r + c] = r == c ? 1.0 : 0.0;
  }
  [[unroll]] for (int sweep = 0; sweep < kPolarSweeps; ++sweep) {
    polar_jacobi(0, 1);
    polar_jacobi(0, 2);
    polar_jacobi(1, 2);
  }
  polar_sort_pair(0, 1);
  polar_sort_pair(0, 2);
  polar_sort_pair(1, 2);
  polar_givens(0, 1, 0);
  polar_givens(0, 2, 0);
  polar_givens(1, 2, 1);
  mat3 r;
  [[unroll]] for (int i = 0; i < 3; ++i) [[unroll]] for (int j = 0; j < 3; ++j)
    r[i][j] = pU[3 * i] * pV[3 * j] + pU[3 * i + 1] * pV[3 * j + 1] + pU[3 * i + 2] * pV[3 * j + 2];
  return r;
}
