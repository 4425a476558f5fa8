#include "kernels_ref/polar3.hpp"

#include <cmath>
#include <limits>

namespace ratbody::ref {
namespace {

template <class T>
T select(bool c, T a, T b) {  // GLSL: mix(b, a, c) / a ternary on scalars
  return c ? a : b;
}

// m ← Gᵀ m G for the Jacobi rotation G in plane (p, q): G_pp = G_qq = c, G_pq = s, G_qp = −s.
template <class T>
void jacobi_rotate(T S[9], T V[9], int p, int q) {
  const T tiny = std::numeric_limits<T>::min() * T(16);
  const T spq = S[3 * p + q], spp = S[3 * p + p], sqq = S[3 * q + q];
  const bool skip = std::abs(spq) <= std::numeric_limits<T>::epsilon() * T(1e-3) * (std::abs(spp) + std::abs(sqq)) + tiny;
  const T theta = (sqq - spp) / (T(2) * select(skip, T(1), spq));
  const T t = select(theta >= T(0), T(1), T(-1)) / (std::abs(theta) + std::sqrt(theta * theta + T(1)));
  const T c = select(skip, T(1), T(1) / std::sqrt(t * t + T(1)));
  const T s = select(skip, T(0), t * c);
  // S ← S G (columns p, q), then S ← Gᵀ S (rows p, q); V ← V G.
  for (int k = 0; k < 3; ++k) {
    const T kp = S[3 * k + p], kq = S[3 * k + q];
    S[3 * k + p] = c * kp - s * kq;
    S[3 * k + q] = s * kp + c * kq;
    const T vp = V[3 * k + p], vq = V[3 * k + q];
    V[3 * k + p] = c * vp - s * vq;
    V[3 * k + q] = s * vp + c * vq;
  }
  for (int k = 0; k < 3; ++k) {
    const T pk = S[3 * p + k], qk = S[3 * q + k];
    S[3 * p + k] = c * pk - s * qk;
    S[3 * q + k] = s * pk + c * qk;
  }
}

// If S_jj > S_ii (eigenvalue order wrong) swap columns i, j of V, negating one of them (det V stays +1).
template <class T>
void sort_pair(T S[9], T V[9], int i, int j) {
  const bool swap = S[3 * j + j] > S[3 * i + i];
  const T si = S[3 * i + i], sj = S[3 * j + j];
  S[3 * i + i] = select(swap, sj, si);
  S[3 * j + j] = select(swap, si, sj);
  for (int k = 0; k < 3; ++k) {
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
  T A[9], S[9], V[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, U[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, B[9];
  for (int k = 0; k < 9; ++k) A[k] = a_in[k] * inv_scale;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) S[3 * i + j] = A[i] * A[j] + A[3 + i] * A[3 + j] + A[6 + i] * A[6 + j];
  for (int sweep = 0; sweep < kPolarSweeps; ++sweep) {
    jacobi_rotate(S, V, 0, 1);
    jacobi_rotate(S, V, 0, 2);
    jacobi_rotate(S, V, 1, 2);
  }
  sort_pair(S, V, 0, 1);
  sort_pair(S, V, 0, 2);
  sort_pair(S, V, 1, 2);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) B[3 * i + j] = A[3 * i] * V[j] + A[3 * i + 1] * V[3 + j] + A[3 * i + 2] * V[6 + j];
  givens(B, U, 0, 1, 0);
  givens(B, U, 0, 2, 0);
  givens(B, U, 1, 2, 1);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = U[3 * i] * V[3 * j] + U[3 * i + 1] * V[3 * j + 1] + U[3 * i + 2] * V[3 * j + 2];
}

template void polar3<float>(const float[9], float[9]);
template void polar3<double>(const double[9], double[9]);

}  // namespace ratbody::ref
