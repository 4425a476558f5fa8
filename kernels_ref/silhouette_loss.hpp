// CPU reference of shaders/silhouette_loss.comp and shaders/silhouette_loss_reduce.comp: L_s, the silhouette
// loss (DESIGN.md, "Losses"; the model's double definition is src/model/silhouette_loss.cpp), per frame with
// its gradient, for many frames (formulas: ratbody::SilhouetteLossOp).
//
// Pass 1, per (frame b, point j): for every view v in order whose camera sees x_j in front (z_c > 1 mm), the
// distance D_v(π_v(x_j)) (bilinear; beyond the image border the border's value plus the overshoot) and its
// gradient Jᵀ ∇D, summed over the views in order: point_sums[2 (b n + j)] = Σ D, [.. + 1] = the number of
// views counted, grad[(b n + j) 3 + d] = Σ (Jᵀ ∇D)_d. Pass 2, per frame: the points' sums in 64 strided partial
// sums (lane t sums points t, t + 64, …), then a tree (lane t += lane t + w for w = 32, 16, …, 1): loss[2 b] =
// the sum, loss[2 b + 1] = the count; then grad /= count (0 when count is 0). The same sums in the same order
// on every backend, no atomics.
//
// Camera record (kSilhouetteCameraFloats = 28 floats, 7 vec4s; words stored by their bits):
//   0- 3  R00 R01 R02 t0        (world -> camera: x_c = R X + t, mm)
//   4- 7  R10 R11 R12 t1
//   8-11  R20 R21 R22 t2
//  12-15  fx  skew cx  cy       (K = [fx skew cx; 0 fy cy; 0 0 1])
//  16-19  fy  k1   k2  k3
//  20-23  p1  p2   width height (words; width 0: an empty slot, skipped and not counted)
//  24-27  dt_offset 0 0 0       (word: the view's height × width distance transform, row-major, starts at dt[dt_offset])
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "ratbody/ops.hpp"

namespace ratbody::ref {

inline constexpr uint32_t kSilhouetteLanes = 64;  // pass 2's partial sums (the kernel's workgroup)

// Packs one camera record. K row-major 3×3 (K[3], K[6], K[7] are not used: 0, 0, 1), dist = k1 k2 p1 p2 k3,
// R row-major 3×3, t (mm).
void silhouette_camera_record(const double K[9], const double dist[5], const double R[9], const double t[3],
                              uint32_t width, uint32_t height, uint32_t dt_offset, float* record);
// An empty slot (width 0).
void silhouette_empty_record(float* record);

inline uint32_t silhouette_word(const float* f) {
  uint32_t w;
  std::memcpy(&w, f, 4);
  return w;
}

// D and ∇D at (u, v) of a W × H distance transform d (W, H >= 2): model::SilhouetteView::sample's formulas.
template <class T>
T silhouette_sample(const float* d, uint32_t W, uint32_t H, T u, T v, T& gu, T& gv) {
  const T cu = std::clamp(u, T(0), T(W - 1)), cv = std::clamp(v, T(0), T(H - 1));
  const uint32_t x0 = std::min(uint32_t(cu), W - 2), y0 = std::min(uint32_t(cv), H - 2);
  const T fx = cu - T(x0), fy = cv - T(y0);
  const size_t o = size_t(y0) * W + x0;
  const T d00 = d[o], d10 = d[o + 1], d01 = d[o + W], d11 = d[o + W + 1];
  T value = (T(1) - fy) * ((T(1) - fx) * d00 + fx * d10) + fy * ((T(1) - fx) * d01 + fx * d11);
  gu = (T(1) - fy) * (d10 - d00) + fy * (d11 - d01);
  gv = (T(1) - fx) * (d01 - d00) + fx * (d11 - d10);
  const T ou = u - cu, ov = v - cv;
  const T beyond = std::sqrt(ou * ou + ov * ov);
  if (beyond > T(0)) {
    value += beyond;
    if (ou != T(0)) gu = ou / beyond;
    if (ov != T(0)) gv = ov / beyond;
  }
  return value;
}

// Pass 1 (see above). T = float is the kernel's arithmetic; T = double serves the finite-difference test.
template <class T>
void silhouette_point_sums(uint32_t frames, uint32_t n, uint32_t views, const float* cameras, const float* dt,
                           const T* x, T* point_sums, T* grad) {
  for (uint32_t b = 0; b < frames; ++b)
    for (uint32_t j = 0; j < n; ++j) {
      const T* X = x + (size_t(b) * n + j) * 3;
      T sum = 0, count = 0, g0 = 0, g1 = 0, g2 = 0;
      for (uint32_t v = 0; v < views; ++v) {
        const float* c = cameras + (size_t(b) * views + v) * kSilhouetteCameraFloats;
        const uint32_t W = silhouette_word(c + 22), H = silhouette_word(c + 23);
        if (W == 0) continue;
        const T xc0 = T(c[0]) * X[0] + T(c[1]) * X[1] + T(c[2]) * X[2] + T(c[3]);
        const T xc1 = T(c[4]) * X[0] + T(c[5]) * X[1] + T(c[6]) * X[2] + T(c[7]);
        const T z = T(c[8]) * X[0] + T(c[9]) * X[1] + T(c[10]) * X[2] + T(c[11]);
        if (!(z > T(1))) continue;
        const T fxl = c[12], skew = c[13], cx = c[14], cy = c[15], fyl = c[16], k1 = c[17], k2 = c[18], k3 = c[19];
        const T p1 = c[20], p2 = c[21];
        const T px = xc0 / z, py = xc1 / z, r2 = px * px + py * py;
        const T radial = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
        const T xd = px * radial + T(2) * p1 * px * py + p2 * (r2 + T(2) * px * px);
        const T yd = py * radial + p1 * (r2 + T(2) * py * py) + T(2) * p2 * px * py;
        const T u = fxl * xd + skew * yd + cx, w = fyl * yd + cy;
        T gu, gw;
        sum += silhouette_sample<T>(dt + silhouette_word(c + 24), W, H, u, w, gu, gw);
        count += T(1);
        // Jᵀ ∇D: through K, the distortion, the division by z and R.
        const T dradial = k1 + r2 * (T(2) * k2 + T(3) * k3 * r2);
        const T d00 = radial + T(2) * px * px * dradial + T(2) * p1 * py + T(6) * p2 * px;
        const T d01 = T(2) * px * py * dradial + T(2) * p1 * px + T(2) * p2 * py;
        const T d11 = radial + T(2) * py * py * dradial + T(6) * p1 * py + T(2) * p2 * px;
        const T gxd = fxl * gu, gyd = skew * gu + fyl * gw;
        const T gx = d00 * gxd + d01 * gyd, gy = d01 * gxd + d11 * gyd;
        const T gc0 = gx / z, gc1 = gy / z, gc2 = -(px * gx + py * gy) / z;
        g0 += T(c[0]) * gc0 + T(c[4]) * gc1 + T(c[8]) * gc2;
        g1 += T(c[1]) * gc0 + T(c[5]) * gc1 + T(c[9]) * gc2;
        g2 += T(c[2]) * gc0 + T(c[6]) * gc1 + T(c[10]) * gc2;
      }
      const size_t o = size_t(b) * n + j;
      point_sums[2 * o] = sum, point_sums[2 * o + 1] = count;
      grad[3 * o] = g0, grad[3 * o + 1] = g1, grad[3 * o + 2] = g2;
    }
}

// Pass 2 (see above): loss (2 per frame) from the points' sums; grad scaled in place.
template <class T>
void silhouette_frame_sums(uint32_t frames, uint32_t n, const T* point_sums, T* loss, T* grad) {
  for (uint32_t b = 0; b < frames; ++b) {
    T s[kSilhouetteLanes], c[kSilhouetteLanes];
    for (uint32_t t = 0; t < kSilhouetteLanes; ++t) {
      s[t] = 0, c[t] = 0;
      for (uint32_t j = t; j < n; j += kSilhouetteLanes) {
        s[t] += point_sums[2 * (size_t(b) * n + j)];
        c[t] += point_sums[2 * (size_t(b) * n + j) + 1];
      }
    }
    for (uint32_t w = kSilhouetteLanes / 2; w > 0; w /= 2)
      for (uint32_t t = 0; t < w; ++t) s[t] += s[t + w], c[t] += c[t + w];
    loss[2 * b] = s[0], loss[2 * b + 1] = c[0];
    for (size_t i = size_t(b) * n * 3; i < size_t(b + 1) * n * 3; ++i) grad[i] = c[0] > T(0) ? grad[i] / c[0] : T(0);
  }
}

}  // namespace ratbody::ref
