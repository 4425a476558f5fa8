// CPU reference of shaders/splat_ssim_blur.comp + splat_ssim.comp + splat_ssim_grad.comp (ratbody::SplatSsimOp):
// the photometric loss λ·L1 + (1 − λ)(1 − SSIM) of 3DGS and its gradient, in double.
//
// Per channel, with G the 11×11 Gaussian window (σ 1.5, normalised; separable, zero padding — 3DGS's
// conv2d(padding = 5)): μx = G⋆x, μy = G⋆y, P = G⋆x², Q = G⋆xy, σx² = P − μx², σy² = G⋆y² − μy², σxy = Q − μx μy,
//   S = (2 μx μy + C1)(2 σxy + C2) / ((μx² + μy² + C1)(σx² + σy² + C2)).
// With A1, A2, B1, B2 the four factors: ∂S/∂μx = 2 μy A2/(B1 B2) − 2 μx S/B1, ∂S/∂σx² = −S/B2,
// ∂S/∂σxy = 2 A1/(B1 B2); through σx² and σxy: a = ∂S/∂μx − 2 μx ∂S/∂σx² − μy ∂S/∂σxy, b = ∂S/∂σx², c = ∂S/∂σxy
// (the partials of S with respect to μx, P, Q). G is symmetric, so the adjoint of G⋆ with zero padding is G⋆:
//   ∂(Σ S)/∂x = G⋆a + 2 x G⋆b + y G⋆c,   ∂L/∂x = λ sign(x − y)/N − (1 − λ)/N ∂(Σ S)/∂x.
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>

#include "ratbody/ops.hpp"

namespace ratbody::ref {

inline constexpr int kSsimRadius = 5;
inline constexpr double kSsimSigma = 1.5, kSsimC1 = 0.01 * 0.01, kSsimC2 = 0.03 * 0.03;

inline std::vector<double> ssim_window() {
  std::vector<double> w(2 * kSsimRadius + 1);
  double s = 0;
  for (int i = -kSsimRadius; i <= kSsimRadius; ++i) s += w[i + kSsimRadius] = std::exp(-i * i / (2 * kSsimSigma * kSsimSigma));
  for (double& v : w) v /= s;
  return w;
}

// G⋆ of a width × height single-channel map (zero padding), separable.
inline std::vector<double> ssim_blur(const std::vector<double>& m, uint32_t width, uint32_t height) {
  const std::vector<double> w = ssim_window();
  std::vector<double> h(m.size(), 0.0), out(m.size(), 0.0);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) {
      double s = 0;
      for (int k = -kSsimRadius; k <= kSsimRadius; ++k) {
        const int xx = int(x) + k;
        if (xx >= 0 && xx < int(width)) s += w[k + kSsimRadius] * m[size_t(y) * width + xx];
      }
      h[size_t(y) * width + x] = s;
    }
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) {
      double s = 0;
      for (int k = -kSsimRadius; k <= kSsimRadius; ++k) {
        const int yy = int(y) + k;
        if (yy >= 0 && yy < int(height)) s += w[k + kSsimRadius] * h[size_t(yy) * width + x];
      }
      out[size_t(y) * width + x] = s;
    }
  return out;
}

// sums[0] = Σ|x − y|, sums[1] = Σ S; d_image = ∂L/∂x (when not null).
template <class T>
void splat_ssim(const SplatSsimOp& op, const T* image, const T* target, T* sums, T* d_image) {
  const uint32_t W = op.width, H = op.height;
  const size_t np = size_t(W) * H;
  const double N = 3.0 * double(np), lam = op.l1_weight;
  double l1 = 0, ssim = 0;
  for (int ch = 0; ch < 3; ++ch) {
    std::vector<double> x(np), y(np), xx(np), yy(np), xy(np);
    for (size_t q = 0; q < np; ++q) {
      x[q] = double(image[3 * q + ch]), y[q] = double(target[3 * q + ch]);
      xx[q] = x[q] * x[q], yy[q] = y[q] * y[q], xy[q] = x[q] * y[q];
    }
    const auto mx = ssim_blur(x, W, H), my = ssim_blur(y, W, H), P = ssim_blur(xx, W, H), Py = ssim_blur(yy, W, H),
               Q = ssim_blur(xy, W, H);
    std::vector<double> a(np), b(np), c(np);
    for (size_t q = 0; q < np; ++q) {
      const double sx = P[q] - mx[q] * mx[q], sy = Py[q] - my[q] * my[q], sxy = Q[q] - mx[q] * my[q];
      const double A1 = 2 * mx[q] * my[q] + kSsimC1, A2 = 2 * sxy + kSsimC2;
      const double B1 = mx[q] * mx[q] + my[q] * my[q] + kSsimC1, B2 = sx + sy + kSsimC2;
      const double S = A1 * A2 / (B1 * B2);
      ssim += S;
      l1 += std::abs(x[q] - y[q]);
      const double dmu = 2 * my[q] * A2 / (B1 * B2) - 2 * mx[q] * S / B1, dsx = -S / B2, dsxy = 2 * A1 / (B1 * B2);
      a[q] = dmu - 2 * mx[q] * dsx - my[q] * dsxy;
      b[q] = dsx;
      c[q] = dsxy;
    }
    if (!d_image) continue;
    const auto ga = ssim_blur(a, W, H), gb = ssim_blur(b, W, H), gc = ssim_blur(c, W, H);
    for (size_t q = 0; q < np; ++q) {
      const double d = x[q] - y[q];
      const double sgn = d > 0 ? 1.0 : d < 0 ? -1.0 : 0.0;
      const double dS = ga[q] + 2 * x[q] * gb[q] + y[q] * gc[q];
      d_image[3 * q + ch] = T(lam * sgn / N - (1 - lam) / N * dS);
    }
  }
  sums[0] = T(l1);
  sums[1] = T(ssim);
}

}  // namespace ratbody::ref
