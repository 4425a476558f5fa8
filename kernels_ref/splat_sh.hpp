// CPU reference of shaders/splat_sh_colour.comp and shaders/splat_sh_colour_backward.comp: view-dependent colour
// from degree-1 spherical harmonics (ratbody::SplatShColourOp), 3DGS's convention, and its backward. Plain double
// arithmetic, whatever T stores.
//
// Per Gaussian i (mean X, base colour b (3), degree-1 coefficients s (9, channel-major: s[3c + j])):
//   d = X − C (C the camera centre, −Rᵀ t), r = |d|, u = d / r = (x, y, z);
//   Y = (−C1 y, C1 z, −C1 x) (3DGS's order of the degree-1 basis, C1 = 0.4886025119029199);
//   raw_c = b_c + Σ_j Y_j s[3c + j],   colour_c = max(raw_c, 0).
// b is 3DGS's 0.5 + C0·f_dc (C0 = 0.28209479177387814) kept in colour units, so the DC coefficient is
// f_dc = (b − 0.5) / C0 and degree 0 is the plain RGB colour. The backward follows 3DGS: a channel clamped
// (raw_c < 0) passes no gradient; through u to the mean, ∂u/∂X = (I − u uᵀ) / r.
#pragma once
#include <cmath>
#include <cstdint>

#include "ratbody/ops.hpp"

namespace ratbody::ref {

inline void splat_sh_direction(const double* C, const double* X, double* u, double& r) {
  const double d[3] = {X[0] - C[0], X[1] - C[1], X[2] - C[2]};
  r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  for (int k = 0; k < 3; ++k) u[k] = d[k] / r;
}

// Forward: colour (3n) from means (3n), base (3n), sh1 (9n).
template <class T>
void splat_sh_colour(const SplatShColourOp& op, const T* means, const T* base, const T* sh1, T* colour) {
  const double* C = op.centre;
  for (uint32_t i = 0; i < op.n; ++i) {
    double X[3], u[3], r = 0;
    for (int k = 0; k < 3; ++k) X[k] = double(means[3 * i + k]);
    splat_sh_direction(C, X, u, r);
    const double Y[3] = {-kSplatShC1 * u[1], kSplatShC1 * u[2], -kSplatShC1 * u[0]};
    for (int c = 0; c < 3; ++c) {
      double raw = double(base[3 * i + c]);
      for (int j = 0; j < 3; ++j) raw += Y[j] * double(sh1[9 * i + 3 * c + j]);
      colour[3 * i + c] = T(raw > 0 ? raw : 0.0);
    }
  }
}

// Backward: from d_colour (3n) to d_base (3n) and d_sh1 (9n), written; the view direction's part of ∂L/∂means is
// ADDED to d_means (3n), which holds the projection's on entry.
template <class T>
void splat_sh_colour_backward(const SplatShColourOp& op, const T* means, const T* base, const T* sh1, const T* d_colour,
                              T* d_base, T* d_sh1, T* d_means) {
  const double* C = op.centre;
  for (uint32_t i = 0; i < op.n; ++i) {
    double X[3], u[3], r = 0;
    for (int k = 0; k < 3; ++k) X[k] = double(means[3 * i + k]);
    splat_sh_direction(C, X, u, r);
    const double Y[3] = {-kSplatShC1 * u[1], kSplatShC1 * u[2], -kSplatShC1 * u[0]};
    double du[3] = {0, 0, 0};
    for (int c = 0; c < 3; ++c) {
      const double s[3] = {double(sh1[9 * i + 3 * c]), double(sh1[9 * i + 3 * c + 1]), double(sh1[9 * i + 3 * c + 2])};
      double raw = double(base[3 * i + c]);
      for (int j = 0; j < 3; ++j) raw += Y[j] * s[j];
      const double g = raw < 0 ? 0.0 : double(d_colour[3 * i + c]);
      d_base[3 * i + c] = T(g);
      for (int j = 0; j < 3; ++j) d_sh1[9 * i + 3 * c + j] = T(g * Y[j]);
      // Y0 = −C1 y, Y1 = C1 z, Y2 = −C1 x.
      du[0] += -g * kSplatShC1 * s[2];
      du[1] += -g * kSplatShC1 * s[0];
      du[2] += g * kSplatShC1 * s[1];
    }
    const double ud = u[0] * du[0] + u[1] * du[1] + u[2] * du[2];
    for (int k = 0; k < 3; ++k) d_means[3 * i + k] = T(double(d_means[3 * i + k]) + (du[k] - u[k] * ud) / r);
  }
}

}  // namespace ratbody::ref
