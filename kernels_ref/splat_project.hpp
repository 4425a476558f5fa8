// CPU reference of shaders/splat_project.comp and shaders/splat_project_backward.comp: EWA projection of 3D
// Gaussians through an undistorted pinhole camera (ratbody::SplatProjectOp), and its backward from the 2D
// gradient records down to the means and covariances. Plain double arithmetic, whatever T stores.
//
// Per Gaussian i (mean X, covariance Σ, opacity o, colour c):
//   x = R X + t;  culled when z < near.
//   J = [fx/z, 0, −fx x'/z²; 0, fy/z, −fy y'/z²],  x' = z·clamp(x/z, lo_x, hi_x) (y' likewise): the EWA Jacobian,
//       clamped as 3DGS / gsplat do for Gaussians far outside the view. [lo_x, hi_x] = SplatCamera::clamp_range_x():
//       the full image's extent widened by 15 % of its width each side (ratbody::splat_image_clamp; ±1.3 tan(half
//       fov) for a centred principal point), carried unchanged by a crop.
//   Σ' = J R Σ Rᵀ Jᵀ + 0.3 I (the low-pass);  culled when det Σ' ≤ 0.  conic = Σ'⁻¹ = (a, b, c).
//   mean2d = (fx x/z + cx, fy y/z + cy) (unclamped).
//   Opacity-aware box: o·exp(−½ d) ≥ 1/255 ⇔ d ≤ k = 2 ln(255 o) (culled when 255 o ≤ 1); the ellipse dᵀΣ'⁻¹d ≤ k
//   has half-extents r_u = √(k Σ'_uu), r_v = √(k Σ'_vv); tiles x0 = floor((u − r_u)/16), x1 = floor((u + r_u)/16) + 1
//   clamped to [0, tiles_x] (y likewise); culled when the box is empty. (1/255 is SplatCutoffs::alpha_min,
//   kernels_ref/splat_cutoffs.hpp; a test may pass 0: every Gaussian in front of the camera covers every tile.)
#pragma once
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "kernels_ref/splat_cutoffs.hpp"
#include "ratbody/ops.hpp"

namespace ratbody::ref {

// The camera-space quantities of one Gaussian (shared by the forward and the backward).
struct SplatView {
  double x[3];            // camera-space mean
  double tx, ty;          // x', y' (clamped)
  bool clamp_x, clamp_y;  // whether the clamp acted
  double J[6];            // 2 × 3 row-major
  double V[9];            // R Σ Rᵀ
  double cov2[3];         // Σ' (a, b, c) with the low-pass
};

inline SplatView splat_view(const SplatCamera& cam, const double* X, const double* s6) {
  SplatView v{};
  const double* R = cam.R;
  for (int r = 0; r < 3; ++r) v.x[r] = R[3 * r] * X[0] + R[3 * r + 1] * X[1] + R[3 * r + 2] * X[2] + cam.t[r];
  const double z = v.x[2];
  const SplatClampRange lx = cam.clamp_range_x(), ly = cam.clamp_range_y();
  const double rx = v.x[0] / z, ry = v.x[1] / z;
  v.clamp_x = rx < lx.lo || rx > lx.hi;
  v.clamp_y = ry < ly.lo || ry > ly.hi;
  v.tx = z * std::clamp(rx, lx.lo, lx.hi);
  v.ty = z * std::clamp(ry, ly.lo, ly.hi);
  v.J[0] = cam.fx / z, v.J[1] = 0, v.J[2] = -cam.fx * v.tx / (z * z);
  v.J[3] = 0, v.J[4] = cam.fy / z, v.J[5] = -cam.fy * v.ty / (z * z);
  const double S[9] = {s6[0], s6[1], s6[2], s6[1], s6[3], s6[4], s6[2], s6[4], s6[5]};
  double RS[9] = {};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) RS[3 * i + j] += R[3 * i + k] * S[3 * k + j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += RS[3 * i + k] * R[3 * j + k];
      v.V[3 * i + j] = s;
    }
  double JV[6] = {};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) JV[3 * i + j] += v.J[3 * i + k] * v.V[3 * k + j];
  double C[4] = {};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 3; ++k) C[2 * i + j] += JV[3 * i + k] * v.J[3 * j + k];
  v.cov2[0] = C[0] + 0.3, v.cov2[1] = C[1], v.cov2[2] = C[3] + 0.3;
  return v;
}

// Forward (ratbody::SplatProjectOp for the layouts).
template <class T>
void splat_project(const SplatProjectOp& op, const T* means, const T* covs, const T* opacity, const T* colour, T* proj,
                   uint32_t* rect, uint32_t* key, uint32_t* count, const SplatCutoffs& cut = {}) {
  const SplatCamera& cam = op.camera;
  const int tiles_x = int(cam.tiles_x()), tiles_y = int(cam.tiles_y());
  for (uint32_t i = 0; i < op.n; ++i) {
    T* rec = proj + size_t(i) * kSplatRecordFloats;
    for (uint32_t k = 0; k < kSplatRecordFloats; ++k) rec[k] = 0;
    rect[4 * i] = rect[4 * i + 1] = rect[4 * i + 2] = rect[4 * i + 3] = 0;
    key[i] = 0xffffffffu;
    count[i] = 0;
    double X[3], S[6];
    for (int k = 0; k < 3; ++k) X[k] = double(means[3 * i + k]);
    for (int k = 0; k < 6; ++k) S[k] = double(covs[6 * i + k]);
    const double o = double(opacity[i]);
    const SplatView v = splat_view(cam, X, S);
    const double z = v.x[2];
    if (!(z >= cam.near)) continue;
    const double det = v.cov2[0] * v.cov2[2] - v.cov2[1] * v.cov2[1];
    if (!(det > 0)) continue;
    const double inv_min = 1.0 / cut.alpha_min;  // 255 (exactly) by default; +inf with alpha_min 0
    if (!(inv_min * o > 1.0)) continue;
    const double k2 = 2.0 * std::log(inv_min * o);
    const double u = cam.fx * v.x[0] / z + cam.cx, w = cam.fy * v.x[1] / z + cam.cy;
    const double ru = std::sqrt(k2 * v.cov2[0]), rv = std::sqrt(k2 * v.cov2[2]);
    auto tile = [](double c, int lim) {  // floor(c / 16) clamped to [0, lim], safe for huge c
      return int(std::floor(std::clamp(c / kSplatTile, -1.0, double(lim) + 1.0)));
    };
    const int x0 = std::clamp(tile(u - ru, tiles_x), 0, tiles_x), x1 = std::clamp(tile(u + ru, tiles_x) + 1, 0, tiles_x);
    const int y0 = std::clamp(tile(w - rv, tiles_y), 0, tiles_y), y1 = std::clamp(tile(w + rv, tiles_y) + 1, 0, tiles_y);
    if (x1 <= x0 || y1 <= y0) continue;
    rec[0] = T(u), rec[1] = T(w);
    rec[2] = T(v.cov2[2] / det), rec[3] = T(-v.cov2[1] / det), rec[4] = T(v.cov2[0] / det);
    rec[5] = T(o);
    for (int k = 0; k < 3; ++k) rec[6 + k] = colour[3 * i + k];
    rec[9] = T(z);
    rect[4 * i] = uint32_t(x0), rect[4 * i + 1] = uint32_t(y0), rect[4 * i + 2] = uint32_t(x1), rect[4 * i + 3] = uint32_t(y1);
    key[i] = std::bit_cast<uint32_t>(float(z));
    count[i] = uint32_t((x1 - x0) * (y1 - y0));
  }
}

// Backward: from the 2D gradient records (∂L/∂ of record fields 0–8: mean2d, conic, opacity, colour) to ∂L/∂means,
// ∂L/∂covs (one entry per stored parameter: the off-diagonal ones carry both Σ_ij and Σ_ji), ∂L/∂opacity,
// ∂L/∂colour. Culled Gaussians (count 0) get zeros.
template <class T>
void splat_project_backward(const SplatProjectOp& op, const T* means, const T* covs, const uint32_t* count,
                            const T* grad2d, T* d_means, T* d_covs, T* d_opacity, T* d_colour) {
  const SplatCamera& cam = op.camera;
  const double* R = cam.R;
  for (uint32_t i = 0; i < op.n; ++i) {
    const T* g = grad2d + size_t(i) * kSplatRecordFloats;
    for (int k = 0; k < 3; ++k) d_means[3 * i + k] = 0, d_colour[3 * i + k] = count[i] ? g[6 + k] : T(0);
    for (int k = 0; k < 6; ++k) d_covs[6 * i + k] = 0;
    d_opacity[i] = count[i] ? g[5] : T(0);
    if (count[i] == 0) continue;
    double X[3], S6[6];
    for (int k = 0; k < 3; ++k) X[k] = double(means[3 * i + k]);
    for (int k = 0; k < 6; ++k) S6[k] = double(covs[6 * i + k]);
    const SplatView v = splat_view(cam, X, S6);
    const double z = v.x[2], x = v.x[0], y = v.x[1];
    // conic = Σ'⁻¹: dΣ' = −Σ'⁻¹ G Σ'⁻¹ with G the symmetric gradient of the conic matrix (b appears twice).
    const double det = v.cov2[0] * v.cov2[2] - v.cov2[1] * v.cov2[1];
    const double Ci[4] = {v.cov2[2] / det, -v.cov2[1] / det, -v.cov2[1] / det, v.cov2[0] / det};
    const double G[4] = {double(g[2]), 0.5 * double(g[3]), 0.5 * double(g[3]), double(g[4])};
    double CG[4] = {}, D[4] = {};
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        for (int k = 0; k < 2; ++k) CG[2 * a + b] += Ci[2 * a + k] * G[2 * k + b];
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        for (int k = 0; k < 2; ++k) D[2 * a + b] -= CG[2 * a + k] * Ci[2 * k + b];
    // Σ' = J V Jᵀ: dV = Jᵀ D J, dJ = 2 D J V (D, V symmetric).
    double dV[9] = {}, DJ[6] = {}, dJ[6] = {};
    for (int a = 0; a < 2; ++a)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 2; ++k) DJ[3 * a + j] += D[2 * a + k] * v.J[3 * k + j];
    for (int i3 = 0; i3 < 3; ++i3)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 2; ++k) dV[3 * i3 + j] += v.J[3 * k + i3] * DJ[3 * k + j];
    for (int a = 0; a < 2; ++a)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) dJ[3 * a + j] += 2.0 * DJ[3 * a + k] * v.V[3 * k + j];
    // V = R Σ Rᵀ: dΣ = Rᵀ dV R.
    double RtdV[9] = {}, dS[9] = {};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        for (int k = 0; k < 3; ++k) RtdV[3 * a + b] += R[3 * k + a] * dV[3 * k + b];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        for (int k = 0; k < 3; ++k) dS[3 * a + b] += RtdV[3 * a + k] * R[3 * k + b];
    d_covs[6 * i + 0] = T(dS[0]);
    d_covs[6 * i + 1] = T(dS[1] + dS[3]);
    d_covs[6 * i + 2] = T(dS[2] + dS[6]);
    d_covs[6 * i + 3] = T(dS[4]);
    d_covs[6 * i + 4] = T(dS[5] + dS[7]);
    d_covs[6 * i + 5] = T(dS[8]);
    // The camera-space mean: through mean2d and through J.
    double dx[3] = {0, 0, 0};
    const double gu = double(g[0]), gv = double(g[1]);
    dx[0] += gu * cam.fx / z;
    dx[1] += gv * cam.fy / z;
    dx[2] += -gu * cam.fx * x / (z * z) - gv * cam.fy * y / (z * z);
    // J00 = fx/z, J02 = −fx x'/z², J11 = fy/z, J12 = −fy y'/z² (x' = x unclamped, = z·lim clamped).
    dx[2] += -dJ[0] * cam.fx / (z * z) - dJ[4] * cam.fy / (z * z);
    if (v.clamp_x)
      dx[2] += dJ[2] * cam.fx * v.tx / (z * z * z);  // x' = z·l: J02 = −fx l / z
    else
      dx[0] += -dJ[2] * cam.fx / (z * z), dx[2] += dJ[2] * 2.0 * cam.fx * x / (z * z * z);
    if (v.clamp_y)
      dx[2] += dJ[5] * cam.fy * v.ty / (z * z * z);
    else
      dx[1] += -dJ[5] * cam.fy / (z * z), dx[2] += dJ[5] * 2.0 * cam.fy * y / (z * z * z);
    for (int k = 0; k < 3; ++k) d_means[3 * i + k] = T(R[k] * dx[0] + R[3 + k] * dx[1] + R[6 + k] * dx[2]);
  }
}

}  // namespace ratbody::ref
