// CPU reference of shaders/splat_rasterize.comp (front-to-back blending per tile, ratbody::SplatRasterizeOp) and
// shaders/splat_rasterize_backward.comp (its backward into one gradient slot per sorted intersection). Plain
// double arithmetic per pixel, whatever T stores.
//
// Forward, pixel p in tile t, over s in ranges of t in order (g = sorted_gaussian[s], record of g):
//   d = mean2d − p, power = −½(a d_u² + c d_v²) − b d_u d_v;  skip when power > 0;
//   α = min(0.99, o e^power);  skip when α < 1/255;  stop (without g) when T (1 − α) < 1e-4
//   (the three cut-offs of kernels_ref/splat_cutoffs.hpp: a test may pass others; the backends never do);
//   C += c α T, T ← T (1 − α), last = s + 1.   image = C + T bg, final_T = T.
// Backward, back to front from s = last − 1 (pixels skip what they skipped): with T_k = T_{k+1} / (1 − α_k) and
// accum the colour behind k (accum ← α c + (1 − α) accum after k),
//   ∂L/∂c_k = α T_k g,  ∂L/∂α_k = Σ_ch g_ch (T_k (c_k,ch − accum_ch) − T_final bg_ch / (1 − α_k)),
//   and when o e^power < 0.99: ∂L/∂o = e^power ∂L/∂α, ∂L/∂power = α ∂L/∂α, ∂power/∂mean2d = −(a d_u + b d_v,
//   b d_u + c d_v), ∂power/∂(a, b, c) = (−½ d_u², −d_u d_v, −½ d_v²).
// Slot s (kSplatRecordFloats) holds Σ over the tile's pixels of intersection s's gradient, in the record layout
// (mean2d, conic, opacity, colour, then 0 0 0); slots of intersections no pixel reached are 0.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "kernels_ref/splat_cutoffs.hpp"
#include "ratbody/ops.hpp"

namespace ratbody::ref {

template <class T>
void splat_rasterize(const SplatRasterizeOp& op, const T* proj, const uint32_t* ranges, const uint32_t* sorted_gaussian,
                     T* image, T* final_T, uint32_t* last, const SplatCutoffs& cut = {}) {
  const uint32_t tiles_x = op.tiles_x();
  for (uint32_t py = 0; py < op.height; ++py)
    for (uint32_t px = 0; px < op.width; ++px) {
      const uint32_t t = (py / kSplatTile) * tiles_x + px / kSplatTile;
      double Tr = 1, C[3] = {0, 0, 0};
      uint32_t l = 0;
      for (uint32_t s = ranges[2 * t]; s < ranges[2 * t + 1]; ++s) {
        const T* r = proj + size_t(sorted_gaussian[s]) * kSplatRecordFloats;
        const double du = double(r[0]) - px, dv = double(r[1]) - py;
        const double power = -0.5 * (double(r[2]) * du * du + double(r[4]) * dv * dv) - double(r[3]) * du * dv;
        if (power > 0) continue;
        const double alpha = std::min(cut.alpha_max, double(r[5]) * std::exp(power));
        if (alpha < cut.alpha_min) continue;
        const double next = Tr * (1 - alpha);
        if (next < cut.t_min) break;
        for (int k = 0; k < 3; ++k) C[k] += double(r[6 + k]) * alpha * Tr;
        Tr = next;
        l = s + 1;
      }
      const size_t q = size_t(py) * op.width + px;
      for (int k = 0; k < 3; ++k) image[3 * q + k] = T(C[k] + Tr * op.background[k]);
      final_T[q] = T(Tr);
      last[q] = l;
    }
}

template <class T>
void splat_rasterize_backward(const SplatRasterizeOp& op, const T* proj, const uint32_t* ranges,
                              const uint32_t* sorted_gaussian, const T* final_T, const uint32_t* last, const T* d_image,
                              T* slots, const SplatCutoffs& cut = {}) {
  std::vector<double> acc(size_t(op.intersections) * kSplatRecordFloats, 0.0);
  const uint32_t tiles_x = op.tiles_x();
  for (uint32_t py = 0; py < op.height; ++py)
    for (uint32_t px = 0; px < op.width; ++px) {
      const uint32_t t = (py / kSplatTile) * tiles_x + px / kSplatTile;
      const size_t q = size_t(py) * op.width + px;
      const double TN = double(final_T[q]);
      const double g[3] = {double(d_image[3 * q]), double(d_image[3 * q + 1]), double(d_image[3 * q + 2])};
      double Tr = TN, accum[3] = {0, 0, 0};
      const uint32_t start = ranges[2 * t];
      for (uint32_t s = last[q]; s-- > start;) {
        const T* r = proj + size_t(sorted_gaussian[s]) * kSplatRecordFloats;
        const double du = double(r[0]) - px, dv = double(r[1]) - py;
        const double a = double(r[2]), b = double(r[3]), c = double(r[4]), o = double(r[5]);
        const double power = -0.5 * (a * du * du + c * dv * dv) - b * du * dv;
        if (power > 0) continue;
        const double e = std::exp(power), alpha = std::min(cut.alpha_max, o * e);
        if (alpha < cut.alpha_min) continue;
        Tr = Tr / (1 - alpha);
        double* out = acc.data() + size_t(s) * kSplatRecordFloats;
        double d_alpha = 0;
        for (int k = 0; k < 3; ++k) {
          const double ck = double(r[6 + k]);
          out[6 + k] += alpha * Tr * g[k];
          d_alpha += g[k] * (Tr * (ck - accum[k]) - TN * op.background[k] / (1 - alpha));
          accum[k] = alpha * ck + (1 - alpha) * accum[k];
        }
        if (o * e < cut.alpha_max) {
          const double d_power = alpha * d_alpha;
          out[5] += e * d_alpha;
          out[0] += -d_power * (a * du + b * dv);
          out[1] += -d_power * (b * du + c * dv);
          out[2] += -0.5 * d_power * du * du;
          out[3] += -d_power * du * dv;
          out[4] += -0.5 * d_power * dv * dv;
        }
      }
    }
  for (size_t i = 0; i < acc.size(); ++i) slots[i] = T(acc[i]);
}

}  // namespace ratbody::ref
