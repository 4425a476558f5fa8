#include "kernels_ref/polar3.hpp"

#include <cmath>
#include <limits>

namespace ratbody::ref {
namespace {

template <class T>
T select(bool c, T a, T b) {  // GLSL: mix(b, a, c) / a ternary on scalars
  return c ? a : b;
}

// One-sided Jacobi (Hestenes) rotation of columns p, q of B (and V) that makes them orthogonal: the rotation
// G (G_pp = G_qq = c, G_pq = s, G_qp = −s) that zeroes (GᵀBᵀBG)_pq, computed from the columns themselves
// (α = ‖b_p‖², β = ‖b_q‖², γ = b_p·b_q), so BᵀB is never formed and small singular values keep their accuracy.
template <class T>
void jacobi_rotate(T B[9], T V[9], int p, int q) {
  const T tiny = std::numeric_limits<T>::min() * T(16);
  T alpha = T(0), beta = T(0), gamma = T(0);
  for (int k = 0; k < 3; ++k) {
    alpha += B[3 * k + p] * B[3 * k + p];
    beta += B[3 * k + q] * B[3 * k + q];
    gamma += B[3 * k + p] * B[3 * k + q];
  }
  const bool skip = std::abs(gamma) <= std::numeric_limits<T>::epsilon() * T(1e-3) * (alpha + beta) + tiny;
  // t = tan φ = sgn ζ / (|ζ| + √(ζ² + 1)) with ζ = (β − α) / 2γ, multiplied through by 2|γ| (no ζ overflow):
  const T tau = beta - alpha, g2 = T(2) * gamma;
  const T sgn = select((tau >= T(0)) == (gamma >= T(0)), T(1), T(-1));
  const T t = sgn * std::abs(g2) / select(skip, T(1), std::abs(tau) + std::sqrt(tau * tau + g2 * g2));
  const T c = select(skip, T(1), T(1) / std::sqrt(t * t + T(1)));
  const T s = select(skip, T(0), t * c);
  for (int k = 0; k < 3; ++k) {
    const T bp = B[3 * k + p], bq = B[3 * k + q];
    B[3 * k + p] = c * bp - s * bq;
    B[3 * k + q] = s * bp + c * bq;
    const T vp = V[3 * k + p], vq = V[3 * k + q];
    V[3 * k + p] = c * vp - s * vq;
    V[3 * k + q] = s * vp + c * vq;
  }
}

// If column j of B is longer than column i, swap columns i, j of B and V, negating one (det V stays +1).
template <class T>
void sort_pair(T B[9], T V[9], int i, int j) {
  T ni = T(0), nj = T(0);
  for (int k = 0; k < 3; ++k) {
    ni += B[3 * k + i] * B[3 * k + i];
    nj += B[3 * k + j] * B[3 * k + j];
  }
  const bool swap = nj > ni;
  for (int k = 0; k < 3; ++k) {
    const T bi = B[3 * k + i], bj = B[3 * k + j];
    B[3 * k + i] = select(swap, bj, bi);
    B[3 * k + j] = select(swap, -bi, bj);
    const T vi = V[3 * k + i], vj = V[3 * k + j];
    V[3 * k + i] = select(swap, vj, vi);
    V[3 * k + j] = select(swap, -vi, vj);
  }
}

// Givens rotation on rows p, q of B zeroing B[q][col]; U ← U Gᵀ (so B = U T holds throughout).
template <class T>
void givens(T B[9], T U[9], int p, int q, int col) {
  const T a = B[3 * p + col], b = B[3 * q + col];
  const T rr = a * a + b * b;
  const bool ok = rr > std::numeric_limits<T>::min() * T(1e4);
  const T inv = T(1) / std::sqrt(select(ok, rr, T(1)));
  const T c = select(ok, a * inv, T(1)), s = select(ok, b * inv, T(0));
  for (int k = 0; k < 3; ++k) {
    const T bp = B[3 * p + k], bq = B[3 * q + k];
    B[3 * p + k] = c * bp + s * bq;
    B[3 * q + k] = -s * bp + c * bq;
    const T up = U[3 * k + p], uq = U[3 * k + q];
    U[3 * k + p] = c * up + s * uq;
    U[3 * k + q] = -s * up + c * uq;
  }
}

}  // namespace

template <class T>
void polar3(const T a_in[9], T r[9]) {
  T scale = T(0);
  for (int k = 0; k < 9; ++k) scale = std::max(scale, std::abs(a_in[k]));
  const T inv_scale = select(scale > T(0) && std::isfinite(scale), T(1) / scale, T(0));
  T B[9], V[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, U[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int k = 0; k < 9; ++k) B[k] = a_in[k] * inv_scale;  // B = A V with V = I
  for (int sweep = 0; sweep < kPolarSweeps; ++sweep) {
    jacobi_rotate(B, V, 0, 1);
    jacobi_rotate(B, V, 0, 2);
    jacobi_rotate(B, V, 1, 2);
  }
  sort_pair(B, V, 0, 1);
  sort_pair(B, V, 0, 2);
  sort_pair(B, V, 1, 2);
  givens(B, U, 0, 1, 0);
  givens(B, U, 0, 2, 0);
  givens(B, U, 1, 2, 1);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = U[3 * i] * V[3 * j] + U[3 * i + 1] * V[3 * j + 1] + U[3 * i + 2] * V[3 * j + 2];
}

template void polar3<float>(const float[9], float[9]);
template void polar3<double>(const double[9], double[9]);

}  // namespace ratbody::ref
