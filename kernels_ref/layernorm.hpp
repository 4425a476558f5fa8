// CPU references of shaders/layernorm.comp and shaders/layernorm_bwd.comp (formulas: ratbody::LayerNormOp).
// Templated on the scalar so that the tests can take finite differences in double. Rows run on the
// reference threads in blocks; the parameter gradients are sums over rows in row order, by column blocks.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "kernels_ref/parallel.hpp"
#include "kernels_ref/softmax.hpp"  // for_rows

namespace ratbody::ref {

template <class T>
void layernorm(uint32_t rows, uint32_t cols, T eps, std::span<const T> x, std::span<const T> gamma,
               std::span<const T> beta, std::span<T> y, std::span<T> mean, std::span<T> rstd) {
  for_rows(rows, cols, [&](uint32_t r) {
    const T* xr = x.data() + size_t(r) * cols;
    double mu = 0, var = 0;
    for (uint32_t c = 0; c < cols; ++c) mu += xr[c];
    mu /= cols;
    for (uint32_t c = 0; c < cols; ++c) var += (xr[c] - mu) * (xr[c] - mu);
    var /= cols;
    const double rs = 1.0 / std::sqrt(var + double(eps));
    for (uint32_t c = 0; c < cols; ++c) y[size_t(r) * cols + c] = T((xr[c] - mu) * rs * gamma[c] + beta[c]);
    mean[r] = T(mu);
    rstd[r] = T(rs);
  });
}

template <class T>
void layernorm_backward(uint32_t rows, uint32_t cols, std::span<const T> x, std::span<const T> gamma,
                        std::span<const T> mean, std::span<const T> rstd, std::span<const T> dy, std::span<T> dx,
                        std::span<T> dgamma, std::span<T> dbeta) {
  for_rows(rows, cols, [&](uint32_t r) {
    const size_t o = size_t(r) * cols;
    double mg = 0, mgx = 0;
    for (uint32_t c = 0; c < cols; ++c) {
      const double xhat = (x[o + c] - double(mean[r])) * rstd[r], g = double(dy[o + c]) * gamma[c];
      mg += g;
      mgx += g * xhat;
    }
    mg /= cols;
    mgx /= cols;
    for (uint32_t c = 0; c < cols; ++c) {
      const double xhat = (x[o + c] - double(mean[r])) * rstd[r], g = double(dy[o + c]) * gamma[c];
      dx[o + c] = T(rstd[r] * (g - mg - xhat * mgx));
    }
  });
  // Parameter gradients: sums over rows, in row order, for a block of columns per task.
  constexpr uint32_t kCols = 32;
  parallel_for((cols + kCols - 1) / kCols, [&](size_t t) {
    const uint32_t c0 = uint32_t(t) * kCols, c1 = std::min(cols, c0 + kCols);
    double dg[kCols] = {}, db[kCols] = {};
    for (uint32_t r = 0; r < rows; ++r)
      for (uint32_t c = c0; c < c1; ++c) {
        const size_t i = size_t(r) * cols + c;
        dg[c - c0] += double(dy[i]) * ((x[i] - double(mean[r])) * rstd[r]);
        db[c - c0] += dy[i];
      }
    for (uint32_t c = c0; c < c1; ++c) {
      dgamma[c] = T(dg[c - c0]);
      dbeta[c] = T(db[c - c0]);
    }
  });
}

}  // namespace ratbody::ref
